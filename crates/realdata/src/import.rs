//! Import the realdata frames as ardet sessions (the [`ardet_session::session`] format).
//!
//! One session folder per scene, flat under the output folder:
//!
//! - **SUN RGB-D**: `sunrgbd_000001/`, … Each SUN RGB-D frame is its own world (the camera at
//!   the origin, no registration between frames), so each is a one-frame session: frames of
//!   unregistered worlds must never share a session, or the semantic map would mix them.
//! - **ScanNet**: `scannet_scene0000_00/`: the 3 posed frames of the scan, frame indices
//!   0, 1, 2 in the order of `index.json`, timestamps 0, 1, 2 s (the frames are a random
//!   subset of the scan, so the timestamps only order them).
//!
//! Per session:
//!
//! - **World.** The datasets' +z-up worlds become ardet's +y-up world with
//!   `X_ardet = M·X_dataset`, `M = [[1,0,0],[0,0,1],[0,−1,0]]`
//!   ([`crate::geometry::ardet_from_dataset`]); `world_from_camera = (M·R, M·t)`; gravity is
//!   the frame's `gravity_camera` as [`ardet_core::Gravity::InCamera`] (checked against
//!   `Rᵀ·(0, 0, −1)` by the reader).
//! - **Intrinsics** from the frame JSON (already in ardet's corner-origin convention); all
//!   frames of a session must share them.
//! - **Images**: the JPEG bytes copied unchanged to `images/NNNNNN.jpg`.
//! - **Points** (`points_in_world`): SUN RGB-D's 50,000-point depth cloud; ScanNet's visible
//!   mesh vertices of the frame (`*.points.bin`); both moved from the camera into the world by
//!   the pose. [`PointsChoice::Sample`] keeps `n` of them, uniformly without replacement
//!   (all when `n ≥ count`), from [`SynthRng::derive`]`(seed, session << 32 | frame)`, where
//!   `session` is the session's position among all sessions of `index.json` (so importing one
//!   data set or both samples the same points) and `frame` the session frame index; the kept
//!   points stay in file order.
//! - **Depth maps** (`depth/NNNNNN.png`) at a quarter of the image resolution
//!   ([`crate::geometry::quarter_intrinsics`]): what an ARCore Depth API or LiDAR
//!   (`sceneDepth`) map of the frame would look like, at a phone-like resolution.
//!   - SUN RGB-D: the full 50,000-point cloud z-buffered (each point into its depth pixel,
//!     minimum z). The cloud samples ~13 % of the Kinect's valid pixels, so some depth pixels
//!     stay holes (`0`) even where the sensor saw something, and the sensor's own holes
//!     (black or shiny surfaces, range > 8 m) are holes too: 25–33 % holes on these frames.
//!   - ScanNet: every mesh vertex of the scene (`vertices.bin`, world → camera by the frame's
//!     pose) splatted as a square of 3 cm half-size (`0.03·f_d/z` depth pixels, clamped to
//!     [0.5, 16]) with a min-z test, skipping `z ≤ 0.05 m`: the visibility rule the realdata
//!     README used. It is a render of the reconstruction, not a sensor: objects missing from
//!     the mesh (the moved office chair) are absent, surfaces are ~3 cm vertex clouds, and
//!     regions the scan never covered are holes (~4 % on these frames).
//! - **COCO ground truth** (`gt_original.json`, `gt_upright.json`): the COCO-mapped objects
//!   only (`coco` non-null). `object_id` = SUN RGB-D's object `id` / ScanNet's `instance_id`;
//!   `bbox` = `box_2d`; `area_px` = the box's area (there is no segmentation; COCO's
//!   small/medium/large ranges use this area); `visible_fraction` = ScanNet's
//!   `visible_fraction` (self-occluded back faces count as hidden, so it is < 1 even for
//!   unoccluded objects), 1.0 for SUN RGB-D (unknown); `truncated` =
//!   `box_3d_projected_truncation` null or ≥ 0.1; `view_azimuth_rad` = azimuth of the camera
//!   centre around the object's vertical axis in its own frame; `distance_m` = ‖box centre −
//!   camera centre‖; `extent_m` = `[sx, sy, sz]`.
//! - **Upright view**: [`GravityOrientation`] with [`OrientConfig::default`] run over the
//!   session's frames in order (as the pipeline does). Upright boxes:
//!   - ScanNet: the tight box of the frame's visible vertices of the instance (`points.bin`
//!     rows with its `instance_id`) projected into the upright camera: the rule that made the
//!     original `box_2d`, so both views are labelled alike;
//!   - SUN RGB-D (human boxes, no per-object points): the ellipse rule
//!     ([`crate::geometry::ellipse_box`]: the box's inscribed ellipse mapped by `A`, its
//!     bounding box, clipped to the canvas), tighter than the hull of the rotated corners.
//! - **Objects** (`session.json`): every non-structural object with a 3D box, COCO or not
//!   (`category` `None`): SUN RGB-D's frame objects, ScanNet's scene instances except walls,
//!   floors and ceilings; `extent_m` = `[sx, sy, sz]`; `world_from_object` = translation
//!   `M·center` (the box *centre*; synthetic objects' origin is their floor contact) and a
//!   rotation by `yaw` about +y.
//! - **`dataset`** in `session.json`: `"sunrgbd"` or `"scannet"`.
//! - **`annotations.json`**: every object of every frame ([`crate::annotations`]).
//!
//! Output is atomic per session: written into `out_dir/.tmp-<name>-<pid>`, then renamed into
//! place; an existing session folder of that name is replaced only once the new one is
//! complete. Everything is read and checked before anything is written, and a failed write
//! removes its temporary folder.

use std::path::{Path, PathBuf};

use ardet_core::{BBox, Category, Gravity, Intrinsics};
use ardet_orient::{GravityOrientation, OrientConfig};
use ardet_session::gt::GtInstance;
use ardet_session::{DepthMap, FrameGt, ObjectInfo, Session, SessionFrame};
use ardet_synth::rng::SynthRng;
use nalgebra::{Isometry3, Point3, Vector3};

use crate::annotations::{AnnotatedBox3d, AnnotatedFrame, AnnotatedObject, Annotations};
use crate::error::{Result, format_err, io_err};
use crate::geometry::{
    ZBuffer, apparent_width, ardet_box_corners, ardet_from_dataset, ardet_object_pose, ardet_pose,
    clip, ellipse_box, project, quarter_intrinsics, view_azimuth,
};
use crate::source::{Dataset, DatasetKind, FrameObject, RealData, RealFrame};

/// Which points each frame keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointsChoice {
    /// Every point of the frame.
    #[default]
    All,
    /// `n` points sampled uniformly without replacement (all when the frame has fewer).
    Sample(usize),
}

/// Import options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImportOptions {
    /// Points per frame.
    pub points: PointsChoice,
    /// Seed of the point sampling.
    pub seed: u64,
}

/// What one written session holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedSession {
    /// Folder name, e.g. `sunrgbd_000001`.
    pub name: String,
    /// The session folder.
    pub dir: PathBuf,
    /// The data set.
    pub kind: DatasetKind,
    /// Number of frames.
    pub frames: usize,
    /// `points_in_world` per frame.
    pub points_per_frame: Vec<usize>,
    /// COCO ground-truth instances, summed over frames (original view).
    pub coco_instances: usize,
    /// Annotated objects, summed over frames (`annotations.json`).
    pub annotated_instances: usize,
}

impl std::fmt::Display for ImportedSession {
    /// `scannet_scene0000_00: 3 frames, 100/100/100 points per frame, 8 COCO objects / 23
    /// objects -> DIR` (the line `ardet import` prints per session).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pts: Vec<String> = self
            .points_per_frame
            .iter()
            .map(|n| n.to_string())
            .collect();
        write!(
            f,
            "{}: {} frame{}, {} points per frame, {} COCO objects / {} objects -> {}",
            self.name,
            self.frames,
            if self.frames == 1 { "" } else { "s" },
            pts.join("/"),
            self.coco_instances,
            self.annotated_instances,
            self.dir.display()
        )
    }
}

/// One session built in memory, ready to write.
#[derive(Debug, Clone)]
pub struct BuiltSession {
    /// Folder name.
    pub name: String,
    /// The data set.
    pub kind: DatasetKind,
    /// The session (images referenced by path, not decoded; depth maps included).
    pub session: Session,
    /// `annotations.json`.
    pub annotations: Annotations,
    /// The source JPEG of each frame (copied to the frame's `image_path`).
    pub jpegs: Vec<PathBuf>,
}

/// Reads the realdata folder `realdata_dir` and writes one session per scene of `which` under
/// `out_dir` (see the module doc). Returns the sessions written, in `index.json` order.
pub fn import(
    realdata_dir: &Path,
    which: Dataset,
    options: ImportOptions,
    out_dir: &Path,
) -> Result<Vec<ImportedSession>> {
    let data = RealData::open(realdata_dir, which)?;
    let built = build(&data, options)?;
    built.iter().map(|b| b.write_atomic(out_dir)).collect()
}

/// The sessions of `data`, in memory.
pub fn build(data: &RealData, options: ImportOptions) -> Result<Vec<BuiltSession>> {
    // Session keys of the whole index, for stable sampling streams.
    let mut all_keys: Vec<String> = Vec::new();
    for e in &data.index.frames {
        let key = session_key(&e.dataset, &e.frame_id, &e.frame_json);
        if !all_keys.contains(&key) {
            all_keys.push(key);
        }
    }
    // Group the selected frames.
    let mut groups: Vec<(String, Vec<&RealFrame>)> = Vec::new();
    for f in &data.frames {
        let e = data
            .index
            .frames
            .iter()
            .find(|e| e.frame_id == f.file.frame_id)
            .ok_or_else(|| {
                format_err(
                    data.root.join("index.json"),
                    "frames",
                    format!("no entry for {}", f.file.frame_id),
                )
            })?;
        let key = session_key(&e.dataset, &e.frame_id, &e.frame_json);
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(f),
            None => groups.push((key, vec![f])),
        }
    }
    let mut out = Vec::with_capacity(groups.len());
    for (key, frames) in groups {
        let session_index = all_keys.iter().position(|k| *k == key).unwrap_or(0) as u64;
        out.push(build_session(data, &frames, session_index, options)?);
    }
    Ok(out)
}

fn session_key(dataset: &str, frame_id: &str, frame_json: &str) -> String {
    if dataset == DatasetKind::ScanNet.realdata_name() {
        let dir = frame_json.rsplit_once('/').map_or("", |(d, _)| d);
        format!("scene:{dir}")
    } else {
        format!("frame:{frame_id}")
    }
}

fn checked_name(name: String, file: &Path) -> Result<String> {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(name)
    } else {
        Err(format_err(
            file,
            "frame_id",
            format!("{name:?} does not make a safe folder name"),
        ))
    }
}

fn build_session(
    data: &RealData,
    frames: &[&RealFrame],
    session_index: u64,
    options: ImportOptions,
) -> Result<BuiltSession> {
    let first = frames[0];
    let kind = first.kind;
    let scene = first.scene.map(|i| &data.scenes[i]);
    let name = match (kind, scene) {
        (DatasetKind::ScanNet, Some(s)) => format!("scannet_{}", s.file.scene_id),
        _ => first.file.frame_id.replace('/', "_"),
    };
    let name = checked_name(name, &first.json_path)?;
    let k0 = frame_intrinsics(first);
    let m = ardet_from_dataset();
    let mut orientation = GravityOrientation::new(OrientConfig::default());
    let mut session_frames = Vec::with_capacity(frames.len());
    let mut gt_original = Vec::with_capacity(frames.len());
    let mut gt_upright = Vec::with_capacity(frames.len());
    let mut annotated = Vec::with_capacity(frames.len());
    let mut jpegs = Vec::with_capacity(frames.len());
    let mut objects: Vec<ObjectInfo> = Vec::new();
    for (fi, f) in frames.iter().enumerate() {
        let index = fi as u64;
        let k = frame_intrinsics(f);
        if k != k0 {
            return Err(format_err(
                &f.json_path,
                "intrinsics",
                format!(
                    "{k:?} differs from {:?} of {}: all frames of a session share intrinsics",
                    k0, first.file.frame_id
                ),
            ));
        }
        let (r, t) = f.rotation_translation();
        let pose = ardet_pose(&r, &t);
        let gravity = Gravity::InCamera(Vector3::from(f.file.gravity_camera));
        // Points.
        let n = f.points.rows;
        let keep: Vec<usize> = match options.points {
            PointsChoice::Sample(s) if s < n => {
                let mut rng = SynthRng::derive(options.seed, (session_index << 32) | index);
                sample_indices(&mut rng, n, s)
            }
            _ => (0..n).collect(),
        };
        let points_in_world: Vec<Point3<f64>> = keep
            .iter()
            .map(|&i| pose * Point3::from(f.point_camera(i)))
            .collect();
        // Depth.
        let k_d = quarter_intrinsics(&k);
        let mut zb = ZBuffer::new(k_d);
        match (kind, scene.and_then(|s| s.vertices.as_ref())) {
            (DatasetKind::ScanNet, Some(v)) => {
                let rt = r.transpose();
                for i in 0..v.rows {
                    let row = v.row(i);
                    let xw = Vector3::new(row[0] as f64, row[1] as f64, row[2] as f64);
                    zb.splat(&(rt * (xw - t)), 0.03, 0.05);
                }
            }
            _ => {
                for i in 0..n {
                    zb.point(&f.point_camera(i));
                }
            }
        }
        let depth = DepthMap {
            intrinsics: k_d,
            data_m: zb.into_depth(),
        };
        // Upright view.
        let upright = orientation.upright_view(&k, &pose, &gravity)?;
        let (wu, hu) = (
            upright.intrinsics.width as f64,
            upright.intrinsics.height as f64,
        );
        let camera_centre = Point3::from(pose.translation.vector);
        let mut inst_o = Vec::new();
        let mut inst_u = Vec::new();
        let mut ann = Vec::with_capacity(f.file.objects.len());
        for (j, o) in f.file.objects.iter().enumerate() {
            let field = format!("objects[{j}]");
            let object_id = match kind {
                DatasetKind::SunRgbd => o.id,
                DatasetKind::ScanNet => o.instance_id.unwrap_or(o.id),
            };
            let b = &o.box_3d;
            let wfo = ardet_object_pose(&b.center, b.yaw);
            let corners = ardet_box_corners(&wfo, &b.size);
            let bo = BBox::new(o.box_2d[0], o.box_2d[1], o.box_2d[2], o.box_2d[3])
                .map_err(|e| format_err(&f.json_path, format!("{field}.box_2d"), e.to_string()))?;
            let bu = match kind {
                DatasetKind::ScanNet => {
                    let col = f.instance_column.unwrap_or(6);
                    let to_upright = upright.world_from_virtual.inverse() * pose;
                    let pts = (0..n)
                        .filter(|&i| f.points.row(i)[col] == object_id as f32)
                        .map(|i| to_upright * Point3::from(f.point_camera(i)).coords);
                    tight_box(&upright.intrinsics, pts, wu, hu)
                        .unwrap_or_else(|| ellipse_box(&bo, &upright.upright_from_original, wu, hu))
                }
                DatasetKind::SunRgbd => ellipse_box(&bo, &upright.upright_from_original, wu, hu),
            };
            let trunc = o.box_3d_projected_truncation;
            let untruncated = trunc.is_some_and(|t| t < 0.1);
            if let Some(cat) = &o.coco {
                let category: Category = cat.parse().map_err(|e: ardet_core::Error| {
                    format_err(&f.json_path, format!("{field}.coco"), e.to_string())
                })?;
                let g = GtInstance {
                    object_id,
                    category,
                    bbox: bo,
                    area_px: bo.area(),
                    visible_fraction: match kind {
                        DatasetKind::ScanNet => o.visible_fraction.unwrap_or(1.0),
                        DatasetKind::SunRgbd => 1.0,
                    },
                    truncated: !untruncated,
                    view_azimuth_rad: view_azimuth(&wfo, &camera_centre),
                    distance_m: (Point3::from(wfo.translation.vector) - camera_centre).norm(),
                    extent_m: b.size,
                };
                inst_o.push(g);
                inst_u.push(GtInstance {
                    bbox: bu,
                    area_px: bu.area(),
                    ..g
                });
            }
            ann.push(annotated_object(
                o,
                object_id,
                &bo,
                &bu,
                &corners,
                &pose,
                &m,
                untruncated,
            ));
            if kind == DatasetKind::SunRgbd {
                objects.push(object_info(object_id, &o.name, o.coco.as_deref(), b)?);
            }
        }
        gt_original.push(FrameGt {
            frame_index: index,
            width: k.width,
            height: k.height,
            instances: inst_o,
        });
        gt_upright.push(FrameGt {
            frame_index: index,
            width: upright.intrinsics.width,
            height: upright.intrinsics.height,
            instances: inst_u,
        });
        annotated.push(AnnotatedFrame {
            index,
            frame_id: f.file.frame_id.clone(),
            objects: ann,
        });
        jpegs.push(f.image_path.clone());
        session_frames.push(SessionFrame {
            index,
            timestamp_s: index as f64,
            world_from_camera: pose,
            gravity,
            points_in_world,
            image_path: Some(format!("images/{index:06}.jpg")),
            image: None,
            depth_path: Some(ardet_session::depth_file_name(index)),
            depth: Some(depth),
            truth: None,
        });
    }
    if let Some(s) = scene {
        for o in s.file.objects.iter().filter(|o| !o.structure) {
            objects.push(object_info(
                o.instance_id,
                &o.name,
                o.coco.as_deref(),
                &o.box_3d,
            )?);
        }
    }
    let source = frames
        .iter()
        .map(|f| f.file.frame_id.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    Ok(BuiltSession {
        name,
        kind,
        session: Session {
            intrinsics: k0,
            seed: None,
            room_size_m: None,
            frames: session_frames,
            gt_original: Some(gt_original),
            gt_upright: Some(gt_upright),
            objects,
            dataset: Some(kind.tag().to_owned()),
        },
        annotations: Annotations {
            format: crate::annotations::FORMAT_NAME.to_owned(),
            version: crate::annotations::FORMAT_VERSION,
            dataset: kind.tag().to_owned(),
            source,
            frames: annotated,
        },
        jpegs,
    })
}

fn frame_intrinsics(f: &RealFrame) -> Intrinsics {
    let k = &f.file.intrinsics;
    Intrinsics {
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
        width: f.file.image.width,
        height: f.file.image.height,
    }
}

/// `s` of `0..n` uniformly without replacement (partial Fisher–Yates), in increasing order.
fn sample_indices(rng: &mut SynthRng, n: usize, s: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in 0..s {
        let j = i + rng.below(n - i);
        idx.swap(i, j);
    }
    idx.truncate(s);
    idx.sort_unstable();
    idx
}

/// The tight box of camera-frame points projected with `k`, clipped to the canvas; `None`
/// when no point lies in front of the camera.
fn tight_box(
    k: &Intrinsics,
    pts: impl Iterator<Item = Vector3<f64>>,
    width: f64,
    height: f64,
) -> Option<BBox> {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for p in pts {
        if let Some((u, v)) = project(k, &p) {
            x0 = x0.min(u);
            y0 = y0.min(v);
            x1 = x1.max(u);
            y1 = y1.max(v);
        }
    }
    x0.is_finite().then(|| clip(x0, y0, x1, y1, width, height))
}

#[allow(clippy::too_many_arguments)]
fn annotated_object(
    o: &FrameObject,
    id: u32,
    bo: &BBox,
    bu: &BBox,
    corners: &[Point3<f64>; 8],
    pose: &Isometry3<f64>,
    m: &nalgebra::Matrix3<f64>,
    untruncated: bool,
) -> AnnotatedObject {
    let b = &o.box_3d;
    let c = m * Vector3::from(b.center);
    AnnotatedObject {
        id,
        name: o.name.clone(),
        coco: o.coco.clone(),
        box_original: [bo.x0, bo.y0, bo.x1, bo.y1],
        box_upright: [bu.x0, bu.y0, bu.x1, bu.y1],
        truncation_3d: o.box_3d_projected_truncation,
        untruncated,
        true_height_m: b.size[2],
        true_width_m: apparent_width(corners, pose),
        true_max_horizontal_m: b.size[0].max(b.size[1]),
        box_3d: AnnotatedBox3d {
            center: [c.x, c.y, c.z],
            size: b.size,
            yaw: b.yaw,
        },
    }
}

fn object_info(
    id: u32,
    name: &str,
    coco: Option<&str>,
    b: &crate::source::Box3d,
) -> Result<ObjectInfo> {
    Ok(ObjectInfo {
        id,
        name: name.to_owned(),
        category: coco.map(str::parse::<Category>).transpose()?,
        extent_m: b.size,
        world_from_object: ardet_object_pose(&b.center, b.yaw),
    })
}

impl BuiltSession {
    /// Counts of this session (as [`import`] reports them), for a session folder `dir`.
    pub fn summary(&self, dir: PathBuf) -> ImportedSession {
        ImportedSession {
            name: self.name.clone(),
            dir,
            kind: self.kind,
            frames: self.session.frames.len(),
            points_per_frame: self
                .session
                .frames
                .iter()
                .map(|f| f.points_in_world.len())
                .collect(),
            coco_instances: self
                .session
                .gt_original
                .iter()
                .flatten()
                .map(|g| g.instances.len())
                .sum(),
            annotated_instances: self
                .annotations
                .frames
                .iter()
                .map(|f| f.objects.len())
                .sum(),
        }
    }

    /// Writes `out_dir/<name>/` atomically: into `out_dir/.tmp-<name>-<pid>` first, then
    /// renamed into place (an existing folder of that name is replaced only then).
    pub fn write_atomic(&self, out_dir: &Path) -> Result<ImportedSession> {
        std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
        let pid = std::process::id();
        let tmp = out_dir.join(format!(".tmp-{}-{pid}", self.name));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
        }
        if let Err(e) = self.write_into(&tmp) {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
        let dst = out_dir.join(&self.name);
        if dst.exists() {
            let old = out_dir.join(format!(".old-{}-{pid}", self.name));
            if old.exists() {
                std::fs::remove_dir_all(&old).map_err(io_err(&old))?;
            }
            std::fs::rename(&dst, &old).map_err(io_err(&dst))?;
            if let Err(e) = std::fs::rename(&tmp, &dst) {
                let _ = std::fs::rename(&old, &dst);
                let _ = std::fs::remove_dir_all(&tmp);
                return Err(io_err(&dst)(e));
            }
            std::fs::remove_dir_all(&old).map_err(io_err(&old))?;
        } else if let Err(e) = std::fs::rename(&tmp, &dst) {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(io_err(&dst)(e));
        }
        Ok(self.summary(dst))
    }

    /// Writes the session's files into `dir` (created).
    fn write_into(&self, dir: &Path) -> Result<()> {
        self.session.write(dir)?;
        for (f, src) in self.session.frames.iter().zip(&self.jpegs) {
            let Some(rel) = &f.image_path else { continue };
            let dst = dir.join(rel);
            if let Some(parent) = dst.parent() {
                std::fs::create_dir_all(parent).map_err(io_err(parent))?;
            }
            // Bytes, not `fs::copy`: the copy gets ordinary permissions, not the source's.
            let bytes = std::fs::read(src).map_err(io_err(src))?;
            std::fs::write(&dst, bytes).map_err(io_err(&dst))?;
        }
        self.annotations.write(dir)
    }
}
