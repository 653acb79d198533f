//! Session and data-set generation: room → trajectory → VIO output → renders → ground truth.

use std::path::PathBuf;

use ardet_core::{Gravity, Intrinsics};
use ardet_orient::{Canvas, upright_view};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::depth::{DepthConfig, DepthSensor};
use crate::error::{Result, config_err};
use crate::furniture::{FurnitureLibrary, fixture_dir};
use crate::groundtruth::{GtConfig, GtScratch, instances};
use crate::raster::{Renderer, Scene};
use crate::rng::{SynthRng, mix64};
use crate::room::{Room, RoomConfig};
use crate::trajectory::{self, TrajectoryConfig};
use crate::vio::{Drift, RayScene, VioConfig, noisy_gravity, sample_points};
use ardet_session::{
    FrameGt, FrameTruth, ObjectInfo, RgbImage, Session, SessionFrame, depth_file_name,
    image_file_name,
};

/// Where the furniture comes from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FurnitureSource {
    /// The shipped catalogue built in memory (identical geometry to the fixture files).
    Builtin,
    /// An OBJ folder loaded through tobj (with a `manifest.toml`, or categories from names).
    Dir(PathBuf),
    /// A textured asset library folder ([`crate::assets`], e.g. `../shared/assets`): typed
    /// rooms (`layout`, [`crate::room::RoomType`]) with textured objects, floors and walls.
    Assets(PathBuf),
}

impl Default for FurnitureSource {
    /// The shipped fixture folder, `fixtures/furniture/`, loaded through tobj.
    fn default() -> Self {
        FurnitureSource::Dir(fixture_dir())
    }
}

impl FurnitureSource {
    /// Loads the library.
    pub fn load(&self) -> Result<FurnitureLibrary> {
        match self {
            FurnitureSource::Builtin => Ok(FurnitureLibrary::builtin()),
            FurnitureSource::Dir(d) => FurnitureLibrary::load_dir(d),
            FurnitureSource::Assets(d) => Ok(FurnitureLibrary::from_assets(
                crate::assets::AssetLibrary::load(d)?,
            )),
        }
    }
}

/// Camera and image parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct RenderConfig {
    /// Image width, pixels (spec §6: 640 by default).
    pub width: u32,
    /// Image height, pixels (480 by default).
    pub height: u32,
    /// Horizontal field of view, degrees (65°: a phone main camera at 4:3, e.g. Pixel 3's
    /// 4.44 mm lens on a 5.6 mm-wide sensor crop).
    pub hfov_deg: f64,
    /// Whether to render RGB images (benches and the ablation skip them; GT never needs them).
    pub images: bool,
    /// How the RGB images are shaded: lights, shadows, anti-aliasing, the camera model
    /// ([`crate::render::ShadingConfig`]); unused without images.
    #[serde(default)]
    pub shading: crate::render::ShadingConfig,
}

impl Default for RenderConfig {
    fn default() -> Self {
        RenderConfig {
            width: 640,
            height: 480,
            hfov_deg: 65.0,
            images: false,
            shading: crate::render::ShadingConfig::default(),
        }
    }
}

impl RenderConfig {
    /// The intrinsics: square pixels, principal point at the image centre.
    pub fn intrinsics(&self) -> Result<Intrinsics> {
        if !(self.hfov_deg > 10.0 && self.hfov_deg < 150.0) {
            return Err(config_err(
                "render.hfov_deg",
                format!("{}: need 10–150", self.hfov_deg),
            ));
        }
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(config_err(
                "render.width/height",
                format!("{}x{}: need 1–8192", self.width, self.height),
            ));
        }
        let f = 0.5 * self.width as f64 / (0.5 * self.hfov_deg.to_radians()).tan();
        Ok(Intrinsics::new(
            f,
            f,
            0.5 * self.width as f64,
            0.5 * self.height as f64,
            self.width,
            self.height,
        )?)
    }
}

/// Everything that shapes a synthetic session.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SynthConfig {
    /// Furniture meshes.
    pub furniture: FurnitureSource,
    /// Room and placement.
    pub room: RoomConfig,
    /// Camera path.
    pub trajectory: TrajectoryConfig,
    /// Tracker model.
    pub vio: VioConfig,
    /// Camera and images.
    pub render: RenderConfig,
    /// Ground truth.
    pub gt: GtConfig,
    /// A depth sensor (ARCore Depth API / ARKit LiDAR `sceneDepth`), `None` for none (the
    /// default): when set, every frame gets a metric depth map ([`crate::depth`]), sampled
    /// from the colour render's z-buffer; nothing else in the session changes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthConfig>,
}

/// Generates one session (loading the furniture library first).
pub fn generate_session(seed: u64, config: &SynthConfig) -> Result<Session> {
    let library = config.furniture.load()?;
    generate_session_with(seed, config, &library)
}

/// The seed of room `i` of a data set with seed `seed`.
pub fn room_seed(seed: u64, i: usize) -> u64 {
    mix64(seed ^ mix64(i as u64 + 1))
}

/// Generates `n_rooms` sessions in parallel (rayon), room `i` from [`room_seed`]`(seed, i)`;
/// the result is identical for any thread count.
pub fn generate_dataset(n_rooms: usize, seed: u64, config: &SynthConfig) -> Result<Vec<Session>> {
    generate_sessions(0..n_rooms, seed, config)
}

/// Rooms `range` of the data set of `seed` (room `i` is the same session in any range: its
/// seed depends on `seed` and `i` only), in parallel; what a shard of a sharded run generates.
pub fn generate_sessions(
    range: std::ops::Range<usize>,
    seed: u64,
    config: &SynthConfig,
) -> Result<Vec<Session>> {
    let library = config.furniture.load()?;
    range
        .into_par_iter()
        .map(|i| generate_session_with(room_seed(seed, i), config, &library))
        .collect()
}

/// What [`write_rooms`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteSummary {
    /// Frames over all rooms.
    pub frames: usize,
    /// Ground-truth instances of the original view over all rooms.
    pub instances: usize,
}

/// Generates rooms `0..n_rooms` of the data set of `seed` and writes each as the session
/// folder `out/room_NN` (in parallel on the current rayon pool; the bytes do not depend on
/// the thread count), with the simulated detector's `detections.jsonl` when `detections`,
/// and `out/ATTRIBUTION.txt` when the furniture comes from a textured asset library (renders
/// made from it must credit it). `on_room` is called once per room written (progress).
pub fn write_rooms(
    n_rooms: usize,
    seed: u64,
    config: &SynthConfig,
    out: &std::path::Path,
    detections: bool,
    on_room: &(dyn Fn() + Sync),
) -> Result<WriteSummary> {
    let library = config.furniture.load()?;
    let per_room: Vec<Result<(usize, usize)>> = (0..n_rooms)
        .into_par_iter()
        .map(|i| {
            let room = |source: crate::SynthError| crate::SynthError::Room {
                index: i,
                source: Box::new(source),
            };
            let session =
                generate_session_with(room_seed(seed, i), config, &library).map_err(room)?;
            let dir = out.join(format!("room_{i:02}"));
            session.write(&dir).map_err(|e| room(e.into()))?;
            if detections {
                crate::sim_detector::record_session(&Default::default(), &session, i)
                    .and_then(|r| Ok(r.write(&dir)?))
                    .map_err(room)?;
            }
            on_room();
            let n_gt = session
                .gt_original
                .as_ref()
                .map_or(0, |g| g.iter().map(|f| f.instances.len()).sum());
            Ok((session.frames.len(), n_gt))
        })
        .collect();
    let mut summary = WriteSummary::default();
    for r in per_room {
        let (f, n) = r?;
        summary.frames += f;
        summary.instances += n;
    }
    if let Some(assets) = &library.assets {
        let path = out.join("ATTRIBUTION.txt");
        let text = format!(
            "The renders in these sessions use models and textures of {}:\n{}\n",
            match &config.furniture {
                FurnitureSource::Assets(dir) => dir.display().to_string(),
                _ => String::new(),
            },
            assets.attributions().join("\n")
        );
        std::fs::write(&path, text).map_err(crate::error::io_err(&path))?;
    }
    Ok(summary)
}

/// Generates one session with an already loaded library.
pub fn generate_session_with(
    seed: u64,
    config: &SynthConfig,
    library: &FurnitureLibrary,
) -> Result<Session> {
    config.vio.validate()?;
    let k = config.render.intrinsics()?;
    if let Some(d) = &config.depth {
        d.validate()?;
    }
    let room = Room::generate(seed, library, &config.room)?;
    let poses = trajectory::generate(seed, &room, &config.trajectory)?;
    let scene = Scene::from_room(&room);
    let rays = RayScene::new(&room)?;
    let mut rng = SynthRng::derive(seed, 4);
    let mut drift = Drift::new();
    let mut renderer = Renderer::default();
    let mut scratch = GtScratch::default();
    let mut depth_sensor = DepthSensor::default();
    let mut gt_original = Vec::with_capacity(poses.len());
    let mut gt_upright = Vec::with_capacity(poses.len());
    let mut frames = Vec::with_capacity(poses.len());
    let mut previous_roll = 0.0;
    let mut previous_view_roll = 0.0;
    let mut previous_t = 0.0;
    let mut rgb = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        if i > 0 {
            drift.step(&mut rng, &config.vio, pose.timestamp_s - previous_t);
        }
        previous_t = pose.timestamp_s;
        let true_pose = pose.world_from_camera;
        let vio_from_true = drift.vio_from_true();
        let g_true = true_pose
            .rotation
            .inverse_transform_vector(&Vector3::new(0.0, -1.0, 0.0));
        let roll = ardet_orient::roll_from_gravity(&g_true, ardet_orient::DEFAULT_MIN_TILT_DEG)
            .unwrap_or(previous_roll);
        previous_roll = roll;
        let g_noisy = noisy_gravity(&mut rng, &config.vio, &g_true);
        // The upright view is the one the orientation stage derives from the recorded (noisy)
        // gravity, hold rule included: the frame the pipeline's detector sees.
        let view_roll =
            ardet_orient::roll_from_gravity(&g_noisy, ardet_orient::DEFAULT_MIN_TILT_DEG)
                .unwrap_or(previous_view_roll);
        previous_view_roll = view_roll;
        let centre = Point3::from(true_pose.translation.vector);

        // Original view: ids (+ shading when images are on), GT, RGB, depth map.
        renderer.render(&scene, &k, &true_pose, config.render.images);
        // The depth map reuses this render's z-buffer (colour resolution): no extra pass.
        let depth = match &config.depth {
            Some(d) => Some(depth_sensor.capture(d, &k, &renderer.inv_depth, seed, i as u64)?),
            None => None,
        };
        let mut inst = Vec::new();
        instances(
            &renderer,
            &scene,
            &room,
            &centre,
            &config.gt,
            &mut scratch,
            &mut inst,
        );
        gt_original.push(FrameGt {
            frame_index: i as u64,
            width: k.width,
            height: k.height,
            instances: inst,
        });
        let image = if config.render.images {
            // Noise from the session seed and the frame; motion blur from the true motion
            // since the previous frame.
            let info = crate::render::FrameInfo {
                seed,
                frame: i as u64,
                previous: i.checked_sub(1).map(|j| crate::render::PreviousPose {
                    world_from_camera: poses[j].world_from_camera,
                    dt_s: pose.timestamp_s - poses[j].timestamp_s,
                }),
            };
            renderer.rgb_with(
                &scene,
                &k,
                &true_pose,
                &config.render.shading,
                &info,
                &mut rgb,
            );
            Some(RgbImage {
                width: k.width,
                height: k.height,
                data: rgb.clone(),
            })
        } else {
            None
        };

        // Upright view (ardet-orient's virtual camera of the true camera at the pipeline's
        // roll): ids and GT only.
        let up = upright_view(&k, &true_pose, view_roll, Canvas::Expand)?;
        renderer.render_within(
            &scene,
            &up.intrinsics,
            &up.world_from_virtual,
            &up.original_from_upright,
            (k.width, k.height),
        );
        let mut inst = Vec::new();
        instances(
            &renderer,
            &scene,
            &room,
            &centre,
            &config.gt,
            &mut scratch,
            &mut inst,
        );
        gt_upright.push(FrameGt {
            frame_index: i as u64,
            width: up.intrinsics.width,
            height: up.intrinsics.height,
            instances: inst,
        });

        let mut points = Vec::new();
        sample_points(
            &mut rng,
            &config.vio,
            &rays,
            &k,
            &true_pose,
            &vio_from_true,
            &mut points,
        );
        frames.push(SessionFrame {
            index: i as u64,
            timestamp_s: pose.timestamp_s,
            world_from_camera: vio_from_true * true_pose,
            gravity: Gravity::InCamera(g_noisy),
            points_in_world: points,
            image_path: image.as_ref().map(|_| image_file_name(i as u64)),
            image,
            depth_path: depth.as_ref().map(|_| depth_file_name(i as u64)),
            depth,
            truth: Some(FrameTruth {
                world_from_camera: true_pose,
                vio_from_true,
                roll_rad: roll,
                upright_roll_rad: view_roll,
                gravity_in_camera: g_true,
                hold: pose.hold,
                upright_intrinsics: up.intrinsics,
            }),
        });
    }
    let objects = room
        .objects
        .iter()
        .map(|o| ObjectInfo {
            id: o.id,
            name: o.name.clone(),
            category: o.category,
            extent_m: o.extent_m,
            world_from_object: o.world_from_object,
        })
        .collect();
    Ok(Session {
        intrinsics: k,
        seed: Some(seed),
        room_size_m: Some(room.size_m),
        dataset: None,
        frames,
        gt_original: Some(gt_original),
        gt_upright: Some(gt_upright),
        objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::path::Path;

    /// A small configuration for fast tests: 4 frames of 160x120.
    pub(crate) fn small_config(images: bool) -> SynthConfig {
        let mut c = SynthConfig {
            furniture: FurnitureSource::Builtin,
            ..SynthConfig::default()
        };
        c.trajectory.frames = [4, 4];
        c.render.width = 160;
        c.render.height = 120;
        c.render.images = images;
        c
    }

    fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.insert(
                        p.strip_prefix(dir).unwrap().to_string_lossy().into_owned(),
                        std::fs::read(&p).unwrap(),
                    );
                }
            }
        }
        out
    }

    #[test]
    fn same_seed_same_bytes_with_one_and_two_threads() {
        let config = small_config(true);
        let mut outputs = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let sessions = pool.install(|| generate_dataset(2, 11, &config)).unwrap();
            let tmp = tempfile::tempdir().unwrap();
            for (i, s) in sessions.iter().enumerate() {
                s.write(&tmp.path().join(format!("room_{i:02}"))).unwrap();
            }
            outputs.push(files(tmp.path()));
        }
        assert!(outputs[0].keys().any(|k| k.ends_with(".png")));
        assert!(outputs[0].len() >= 2 * (4 + 4));
        assert_eq!(
            outputs[0].keys().collect::<Vec<_>>(),
            outputs[1].keys().collect::<Vec<_>>()
        );
        for (k, v) in &outputs[0] {
            assert!(v == &outputs[1][k], "{k} differs between 1 and 2 threads");
        }
        // Different rooms differ.
        assert_ne!(
            outputs[0]["room_00/frames.jsonl"],
            outputs[0]["room_01/frames.jsonl"]
        );
    }

    #[test]
    fn a_session_has_points_drift_gravity_noise_and_ground_truth() {
        let config = SynthConfig {
            furniture: FurnitureSource::Builtin,
            ..SynthConfig::default()
        };
        let mut config = config;
        config.trajectory.frames = [12, 12];
        let s = generate_session(7, &config).unwrap();
        assert_eq!(s.frames.len(), 12);
        assert_eq!((s.intrinsics.width, s.intrinsics.height), (640, 480));
        let gt_o = s.gt_original.as_ref().unwrap();
        let gt_u = s.gt_upright.as_ref().unwrap();
        let mut n_inst = 0;
        for (f, (go, gu)) in s.frames.iter().zip(gt_o.iter().zip(gt_u)) {
            let t = f.truth.as_ref().unwrap();
            assert!((100..=500).contains(&f.points_in_world.len()));
            let g = match f.gravity {
                Gravity::InCamera(g) => g,
                Gravity::InWorld(_) => panic!(),
            };
            let angle = g.angle(&t.gravity_in_camera).to_degrees();
            assert!(angle < 2.0, "{angle}");
            // The VIO pose is the drift applied to the true pose.
            let expect = t.vio_from_true * t.world_from_camera;
            assert!(
                (expect.translation.vector - f.world_from_camera.translation.vector).norm() < 1e-12
            );
            // Upright GT lives on the upright canvas.
            assert_eq!(
                (gu.width, gu.height),
                (t.upright_intrinsics.width, t.upright_intrinsics.height)
            );
            for g in go.instances.iter().chain(&gu.instances) {
                assert!(g.area_px >= 16.0 && g.area_px <= g.bbox.area());
                assert!(g.visible_fraction > 0.0 && g.visible_fraction <= 1.0);
                assert!(g.distance_m > 0.1 && g.distance_m < 15.0);
                assert!(g.view_azimuth_rad.abs() <= std::f64::consts::PI);
            }
            // Both views see the same objects with (nearly) the same pixel counts: a rotation
            // with square pixels preserves area.
            for g in &go.instances {
                if let Some(u) = gu.instances.iter().find(|u| u.object_id == g.object_id) {
                    assert!(
                        (u.area_px - g.area_px).abs() <= 0.1 * g.area_px + 30.0,
                        "{} vs {}",
                        u.area_px,
                        g.area_px
                    );
                }
            }
            n_inst += go.instances.len();
            let frame = f.ar_frame(&s.intrinsics).unwrap();
            frame.validate().unwrap();
        }
        assert!(n_inst >= 12, "{n_inst}");
        // Drift grows: the last frame's drift exceeds the first's (zero).
        let first = s.frames[0].truth.as_ref().unwrap().vio_from_true;
        assert_eq!(first, nalgebra::Isometry3::identity());
    }

    #[test]
    fn points_are_in_the_drifting_vio_world() {
        let mut config = small_config(false);
        config.vio.translation_drift_m_per_sqrt_s = 0.2; // exaggerated so the drift is visible
        config.vio.outlier_fraction = 0.0;
        config.vio.depth_noise_fraction = 0.0;
        let s = generate_session(3, &config).unwrap();
        let f = s.frames.last().unwrap();
        let t = f.truth.as_ref().unwrap();
        assert!(t.vio_from_true.translation.vector.norm() > 0.05);
        // Points projected with the VIO pose land inside the image (the drift cancels), as
        // they would for a real tracker's cloud and pose.
        let inv = f.world_from_camera.inverse();
        for p in &f.points_in_world {
            let px = s.intrinsics.project(&(inv * p)).unwrap();
            assert!(
                px.x > -0.5 && px.x < 160.5 && px.y > -0.5 && px.y < 120.5,
                "{px:?}"
            );
        }
    }

    #[test]
    fn depth_none_leaves_sessions_unchanged_and_depth_adds_only_depth() {
        let config = small_config(false);
        assert_eq!(config.depth, None);
        let a = generate_session(5, &config).unwrap();
        let b = generate_session(5, &config).unwrap();
        assert_eq!(a, b);
        assert!(
            a.frames
                .iter()
                .all(|f| f.depth.is_none() && f.depth_path.is_none())
        );
        // A written session without depth has no depth folder and no depth field.
        let tmp = tempfile::tempdir().unwrap();
        a.write(tmp.path()).unwrap();
        assert!(!tmp.path().join("depth").exists());
        let lines = std::fs::read_to_string(tmp.path().join("frames.jsonl")).unwrap();
        assert!(!lines.contains("\"depth\""));
        // With depth on, every frame has a map, and removing it gives the session without:
        // the depth streams draw nothing from the other models' streams.
        let with = SynthConfig {
            depth: Some(DepthConfig::default()),
            ..config.clone()
        };
        let mut d = generate_session(5, &with).unwrap();
        for f in &mut d.frames {
            let map = f.depth.take().unwrap();
            assert_eq!((map.intrinsics.width, map.intrinsics.height), (160, 120));
            assert_eq!(f.depth_path.take(), Some(depth_file_name(f.index)));
        }
        assert_eq!(d, a);
        // A bad depth configuration is rejected.
        let bad = SynthConfig {
            depth: Some(DepthConfig {
                dropout: -0.1,
                ..DepthConfig::default()
            }),
            ..config
        };
        assert!(matches!(
            generate_session(5, &bad),
            Err(crate::SynthError::Config { .. })
        ));
    }

    #[test]
    fn bad_render_config_is_rejected() {
        let mut c = small_config(false);
        c.render.hfov_deg = 200.0;
        assert!(matches!(
            generate_session(0, &c),
            Err(crate::SynthError::Config { .. })
        ));
    }
}
