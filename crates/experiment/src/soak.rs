//! `ardet soak`: a generated hour of AR detections through the semantic map and the object
//! stage, to show that memory and per-frame cost stay flat once the capacity budget is
//! reached (spec §5.3 capacity, §5.5.5).
//!
//! The stream (no rendering, no point cloud): a camera walks down an endless corridor at
//! 1 m/s, 1.4 m above the floor, at 30 fps. Furniture stands every 0.75 m, alternately 1.5 m
//! to the left and right, eight kinds with real-world sizes. Each frame reports 10 detections:
//! the visible objects nearest the camera (box = hull of the projected 3D box; `loc` on the
//! face towards the camera with 3 cm noise; `p_l ∈ [0.4, 0.95]`; 5 % with a wrong label) and
//! false positives to make up the 10 (random label, box, depth; `p_l ∈ [0.05, 0.5]`). Every
//! object in the corridor is new once passed, the worst case for an unbounded map.
//!
//! Per frame the map ([`ardet::map::OnlineSemanticMap`], Alg. 1, with the budget as its
//! capacity), the paper's fuser and the object stage run on those detections; `frame_us` is
//! their wall time, averaged over each simulated minute; the stream's own generation is not
//! timed. `rss_bytes` is the process's resident set (`/proc/self/statm`).

use std::time::Instant;

use anyhow::{Context, Result};
use ardet::fuse::PaperFuser;
use ardet::map::{MapCapacity, MapConfig, OnlineSemanticMap};
use ardet::objects::{ObjectBox, ObjectConfig, ObjectTracker, UpFrame};
use ardet::scale::ScaleDb;
use ardet_core::nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet_core::{
    ArFrame, BBox, Category, Detection, Factors, FusedDetection, Fuser, Geometry, Gravity,
    Intrinsics, MapContext, MapObservation, SemanticMap, UprightView,
};
use ardet_synth::rng::SynthRng;
use serde::Serialize;

/// Frames per simulated second.
pub const FPS: u64 = 30;
/// Detections per frame.
pub const DETECTIONS_PER_FRAME: usize = 10;
const SPACING_M: f64 = 0.75;
const SIDE_M: f64 = 1.5;
const SPEED_M_PER_S: f64 = 1.0;
const EYE_HEIGHT_M: f64 = 1.4;

/// The kinds of furniture along the corridor: COCO name, `[width, height, depth]` (metres)
/// and the height of its base above the floor.
const KINDS: [(&str, [f64; 3], f64); 8] = [
    ("chair", [0.5, 0.9, 0.5], 0.0),
    ("couch", [2.0, 0.85, 0.9], 0.0),
    ("potted plant", [0.4, 0.8, 0.4], 0.0),
    ("tv", [1.0, 0.6, 0.1], 0.9),
    ("bench", [1.5, 0.5, 0.4], 0.0),
    ("refrigerator", [0.7, 1.8, 0.7], 0.0),
    ("dining table", [1.4, 0.75, 0.8], 0.0),
    ("suitcase", [0.45, 0.65, 0.25], 0.0),
];

/// What `ardet soak` is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoakOptions {
    /// Simulated minutes (30 fps).
    pub minutes: u64,
    /// Capacity of the map (superpoints) and of the object stage (objects); `None`: unbounded,
    /// the paper's map.
    pub budget: Option<usize>,
    /// Seed of the stream.
    pub seed: u64,
}

/// One line of `ardet soak`: the state after each simulated minute.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SoakMinute {
    /// Simulated minutes so far.
    pub minute: u64,
    /// Superpoints in the map.
    pub superpoints: usize,
    /// Objects kept by the object stage (every state).
    pub objects: usize,
    /// Resident set size of the process, bytes.
    pub rss_bytes: u64,
    /// Mean wall time of map + fuser + object stage per frame over this minute, µs.
    pub frame_us: f64,
    /// The slowest frame of this minute, µs.
    pub max_frame_us: f64,
}

impl SoakMinute {
    /// The header of the table `ardet soak` prints.
    pub const TABLE_HEADER: &'static str =
        "minute  superpoints  objects  rss_MiB  frame_us  max_frame_us";

    /// This minute as a row of that table.
    pub fn table_row(&self) -> String {
        format!(
            "{:6}  {:11}  {:7}  {:7.1}  {:8.1}  {:12.1}",
            self.minute,
            self.superpoints,
            self.objects,
            self.rss_bytes as f64 / (1u64 << 20) as f64,
            self.frame_us,
            self.max_frame_us
        )
    }
}

struct Corridor {
    rng: SynthRng,
    kinds: Vec<(Category, [f64; 3], f64)>,
    intrinsics: Intrinsics,
}

impl Corridor {
    fn object(&self, k: u64) -> (Category, ObjectBox) {
        // A fixed hash of k picks the kind, so the corridor is the same for every seed.
        let (label, size, base) = self.kinds[(ardet_core::hash::mix64(k) % 8) as usize];
        let side = if k % 2 == 0 { SIDE_M } else { -SIDE_M };
        let center = Point3::new(2.0 + SPACING_M * k as f64, base + 0.5 * size[1], side);
        // Width along the corridor (+x): yaw 0 on both sides.
        (
            label,
            ObjectBox {
                center,
                size,
                yaw: 0.0,
            },
        )
    }

    fn pose(frame: u64) -> Isometry3<f64> {
        let x = SPEED_M_PER_S * frame as f64 / FPS as f64;
        let sway = 0.05 * (frame as f64 * 0.05).sin();
        let forward = Vector3::new(1.0, 0.0, sway) / (1.0 + sway * sway).sqrt();
        let down = -Vector3::y();
        let right = down.cross(&forward);
        let r = Matrix3::from_columns(&[right, down, forward]);
        Isometry3::from_parts(
            Translation3::new(x, EYE_HEIGHT_M, 0.0),
            UnitQuaternion::from_matrix(&r),
        )
    }

    /// The frame's detections into `out` (cleared first).
    fn detections(
        &mut self,
        pose: &Isometry3<f64>,
        out: &mut Vec<Detection>,
        geo: &mut Vec<Option<Geometry>>,
    ) {
        out.clear();
        geo.clear();
        let up = UpFrame::y_up();
        let eye = Point3::from(pose.translation.vector);
        let k = self.intrinsics;
        let view = identity_view(k, *pose);
        let first = ((eye.x - 2.0) / SPACING_M).floor().max(0.0) as u64;
        for i in first..first + 24 {
            if out.len() == DETECTIONS_PER_FRAME - 2 {
                break;
            }
            let (label, b) = self.object(i);
            let Some(bbox) = b.project(&up, &view) else {
                continue;
            };
            if bbox.width() < 8.0 || bbox.height() < 8.0 || (b.center - eye).norm() > 9.0 {
                continue;
            }
            let Some(vh) = up.horizontal(&(b.center - eye)).try_normalize(1e-9) else {
                continue;
            };
            let (s, c) = (up.azimuth(&vh) - b.yaw).sin_cos();
            let along = b.size[0] * c.abs() + b.size[2] * s.abs();
            let noise =
                Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * 0.03;
            let loc = b.center - vh * (0.5 * along) + noise;
            let label = if self.rng.chance(0.05) {
                self.kinds[self.rng.below(8)].0
            } else {
                label
            };
            let p_l = self.rng.range(0.4, 0.95);
            push(out, geo, bbox, label, p_l, loc, eye, &k);
        }
        while out.len() < DETECTIONS_PER_FRAME {
            let (w, h) = (self.rng.range(20.0, 200.0), self.rng.range(20.0, 200.0));
            let (x0, y0) = (
                self.rng.range(0.0, 640.0 - w),
                self.rng.range(0.0, 480.0 - h),
            );
            let depth = self.rng.range(1.0, 8.0);
            let ray = Vector3::new(
                (x0 + 0.5 * w - k.cx) / k.fx,
                (y0 + 0.5 * h - k.cy) / k.fy,
                1.0,
            );
            let loc = pose * Point3::from(ray * depth);
            let label = self.kinds[self.rng.below(8)].0;
            let p_l = self.rng.range(0.05, 0.5);
            let Ok(bbox) = BBox::new(x0, y0, x0 + w, y0 + h) else {
                continue;
            };
            push(out, geo, bbox, label, p_l, loc, eye, &k);
        }
    }
}

fn identity_view(k: Intrinsics, pose: Isometry3<f64>) -> UprightView {
    UprightView::identity(&ArFrame::new(k, pose, Gravity::arcore_world()))
}

#[allow(clippy::too_many_arguments)]
fn push(
    out: &mut Vec<Detection>,
    geo: &mut Vec<Option<Geometry>>,
    bbox: BBox,
    label: Category,
    p_l: f64,
    loc: Point3<f64>,
    eye: Point3<f64>,
    k: &Intrinsics,
) {
    let d = (loc - eye).norm();
    out.push(Detection { bbox, label, p_l });
    geo.push(Some(Geometry {
        loc,
        distance_m: d,
        size_m: [bbox.width() / k.fx * d, bbox.height() / k.fy * d],
        n_points: 10,
    }));
}

fn rss_bytes() -> u64 {
    let pages = std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<u64>().ok())
        })
        .unwrap_or(0);
    // SAFETY: sysconf only reads a configuration value.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    pages * u64::try_from(page).unwrap_or(4096)
}

/// Runs the stream; `on_minute` sees each minute's line as soon as it is done.
pub fn run_soak(
    options: &SoakOptions,
    mut on_minute: impl FnMut(&SoakMinute),
) -> Result<Vec<SoakMinute>> {
    anyhow::ensure!(options.minutes >= 1, "--minutes must be at least 1");
    anyhow::ensure!(
        options.minutes <= 24 * 60,
        "--minutes must be at most 1440 (one simulated day), got {}",
        options.minutes
    );
    let db = ScaleDb::shipped();
    let capacity = match options.budget {
        Some(max_superpoints) => MapCapacity::Bounded { max_superpoints },
        None => MapCapacity::Unbounded,
    };
    let mut map = OnlineSemanticMap::new(MapConfig {
        capacity,
        ..MapConfig::with_scales(db.table().clone())
    })
    .context("map budget")?;
    let mut tracker = ObjectTracker::new(ObjectConfig {
        max_objects: options.budget,
        ..ObjectConfig::with_scales(db.table().clone())
    })
    .context("object budget")?;
    let kinds = KINDS
        .iter()
        .map(|&(name, size, base)| Ok((Category::from_name(name)?, size, base)))
        .collect::<Result<Vec<_>, ardet_core::Error>>()?;
    let mut corridor = Corridor {
        rng: SynthRng::new(options.seed),
        kinds,
        intrinsics: Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?,
    };
    let (mut dets, mut geo, mut obs, mut p_map, mut fused) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut minutes = Vec::with_capacity(options.minutes as usize);
    let per_minute = 60 * FPS;
    for minute in 1..=options.minutes {
        let (mut total, mut worst) = (0.0_f64, 0.0_f64);
        for f in (minute - 1) * per_minute..minute * per_minute {
            let pose = Corridor::pose(f);
            corridor.detections(&pose, &mut dets, &mut geo);
            let view = identity_view(corridor.intrinsics, pose);
            let start = Instant::now();
            obs.clear();
            obs.extend(dets.iter().zip(&geo).map(|(d, g)| MapObservation {
                label: d.label,
                p_l: d.p_l,
                geometry: *g,
            }));
            p_map.clear();
            map.observe(
                &MapContext::new(f, pose.translation.vector.into()),
                &obs,
                &mut p_map,
            )?;
            fused.clear();
            fused.extend(dets.iter().zip(&geo).zip(&p_map).map(|((d, g), &p_map)| {
                FusedDetection {
                    bbox: d.bbox,
                    label: d.label,
                    p: PaperFuser.fuse(d, &Factors::new(d.p_l, 1.0, p_map)),
                    p_l: d.p_l,
                    p_scale: 1.0,
                    p_map,
                    geometry: *g,
                    object: None,
                }
            }));
            tracker.observe_frame(f, Vector3::y(), &view, &mut fused)?;
            let us = start.elapsed().as_secs_f64() * 1e6;
            total += us;
            worst = worst.max(us);
        }
        let line = SoakMinute {
            minute,
            superpoints: map.len(),
            objects: tracker.len(),
            rss_bytes: rss_bytes(),
            frame_us: total / per_minute as f64,
            max_frame_us: worst,
        };
        on_minute(&line);
        minutes.push(line);
    }
    Ok(minutes)
}
