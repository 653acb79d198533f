//! Handheld camera trajectories: a person walking slowly through the room at 1.2–1.7 m eye
//! height, pointing the phone at furniture, sampled at 1 fps, holding the phone in portrait,
//! landscape (both ways) or tilted in between, in segments.
//!
//! Roll convention: the device roll φ is applied about the camera's optical axis after the
//! look-at rotation, `world_from_camera = world_from_level · Rz(φ)`, so for a level camera the
//! gravity direction in the camera frame is `(sin φ, cos φ, 0)` and the orientation stage's
//! `θ = atan2(gx, gy)` equals φ. The sensor's long side is the image x axis (640 of 640x480):
//! `Landscape` is θ = 0 (upright image), `LandscapeFlipped` θ = 180°, `Portrait` θ = 90°
//! (how a phone's back camera sees the world when held upright), `Tilted` anything at least
//! 15° away from a multiple of 90°.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{Result, SynthError, config_err, io_err};
use crate::rng::SynthRng;
use crate::room::Room;

pub use ardet_session::HoldMode;

/// The hold modes in the order of [`TrajectoryConfig::hold_weights`].
pub const HOLD_MODES: [HoldMode; 4] = [
    HoldMode::Portrait,
    HoldMode::Landscape,
    HoldMode::LandscapeFlipped,
    HoldMode::Tilted,
];

/// Trajectory parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct TrajectoryConfig {
    /// Range of the number of frames `[min, max]` (spec §6: 60–120).
    pub frames: [usize; 2],
    /// Frame rate, frames per second (spec §6: 1 fps, like the paper's sampled sessions).
    pub fps: f64,
    /// Range of the user's eye height, metres (spec §6: 1.2–1.7 m, seated to standing).
    pub eye_height_m: [f64; 2],
    /// Slow eye-height variation (amplitude), metres: people crouch a little and straighten.
    pub eye_height_wobble_m: f64,
    /// Range of walking speed while scanning, m/s (0.15–0.5: slower than the 1.4 m/s of
    /// normal walking, as people move when pointing a phone at things).
    pub speed_m_s: [f64; 2],
    /// Range of frames spent looking at one object before turning to the next.
    pub frames_per_target: [usize; 2],
    /// Range of the length of a hold segment (portrait, landscape, ...), frames.
    pub hold_segment_frames: [usize; 2],
    /// Weights of [`HoldMode::Portrait`], `Landscape`, `LandscapeFlipped`, `Tilted`
    /// (portrait is how phones are mostly held; flipped landscape is rarer).
    pub hold_weights: [f64; 4],
    /// Roll wobble within a segment (sd), degrees: a hand never holds the phone exactly level.
    pub roll_wobble_deg: f64,
    /// Hand jitter of the pointing direction (sd per axis), degrees.
    pub jitter_deg: f64,
    /// How far the aim point wanders around the target's centre (sd), metres.
    pub aim_jitter_m: f64,
    /// A real phone trajectory (see [`MotionProfile::load`]) that drives speed, jitter and
    /// height changes instead of the synthetic ranges.
    pub motion_file: Option<PathBuf>,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        TrajectoryConfig {
            frames: [60, 120],
            fps: 1.0,
            eye_height_m: [1.2, 1.7],
            eye_height_wobble_m: 0.05,
            speed_m_s: [0.15, 0.5],
            frames_per_target: [3, 8],
            hold_segment_frames: [6, 20],
            hold_weights: [0.4, 0.3, 0.1, 0.2],
            roll_wobble_deg: 4.0,
            jitter_deg: 1.0,
            aim_jitter_m: 0.15,
            motion_file: None,
        }
    }
}

impl TrajectoryConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if self.frames[0] == 0
            || self.frames[0] > self.frames[1]
            || self.frames[1] > ardet_core::limits::MAX_FRAMES
        {
            return Err(config_err(
                "trajectory.frames",
                format!(
                    "{:?}: need 1 ≤ min ≤ max ≤ {} (ardet_core::limits::MAX_FRAMES)",
                    self.frames,
                    ardet_core::limits::MAX_FRAMES
                ),
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(config_err(
                "trajectory.fps",
                format!("{}: need > 0", self.fps),
            ));
        }
        if !(self.eye_height_m[0] > 0.2
            && self.eye_height_m[0] <= self.eye_height_m[1]
            && self.eye_height_m[1] < 2.3)
        {
            return Err(config_err(
                "trajectory.eye_height_m",
                format!("{:?}: need 0.2 < min ≤ max < 2.3", self.eye_height_m),
            ));
        }
        if !(self.speed_m_s[0] >= 0.0
            && self.speed_m_s[0] <= self.speed_m_s[1]
            && self.speed_m_s[1].is_finite())
        {
            return Err(config_err(
                "trajectory.speed_m_s",
                format!("{:?}", self.speed_m_s),
            ));
        }
        if self.frames_per_target[0] == 0 || self.frames_per_target[0] > self.frames_per_target[1] {
            return Err(config_err(
                "trajectory.frames_per_target",
                format!("{:?}", self.frames_per_target),
            ));
        }
        if self.hold_segment_frames[0] == 0
            || self.hold_segment_frames[0] > self.hold_segment_frames[1]
        {
            return Err(config_err(
                "trajectory.hold_segment_frames",
                format!("{:?}", self.hold_segment_frames),
            ));
        }
        if self
            .hold_weights
            .iter()
            .any(|w| !(w.is_finite() && *w >= 0.0))
            || self.hold_weights.iter().sum::<f64>() <= 0.0
        {
            return Err(config_err(
                "trajectory.hold_weights",
                format!("{:?}", self.hold_weights),
            ));
        }
        for (f, v) in [
            ("trajectory.eye_height_wobble_m", self.eye_height_wobble_m),
            ("trajectory.roll_wobble_deg", self.roll_wobble_deg),
            ("trajectory.jitter_deg", self.jitter_deg),
            ("trajectory.aim_jitter_m", self.aim_jitter_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(f, format!("{v}: need finite ≥ 0")));
            }
        }
        Ok(())
    }
}

/// One true camera pose of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPose {
    /// Capture time, seconds.
    pub timestamp_s: f64,
    /// True pose (OpenCV camera, room world, +Y up).
    pub world_from_camera: Isometry3<f64>,
    /// How the phone is held in this frame.
    pub hold: HoldMode,
    /// The object the user aims at.
    pub target_object: u32,
}

/// Speed, jitter and height changes of a real phone path, resampled at 1 Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionProfile {
    /// Distance travelled in each 1-s interval, metres.
    pub step_m: Vec<f64>,
    /// Deviation of the orientation at each second from the slerp midpoint of its neighbours
    /// one second before and after (the hand's jitter at 1 Hz), radians.
    pub jitter_rad: Vec<f64>,
    /// Height relative to the path's mean height, metres.
    pub height_offset_m: Vec<f64>,
}

impl MotionProfile {
    /// Loads a phone trajectory file of `../shared/trajectories/`: after `#` header lines,
    /// either ARKit lines (`timestamp_ns` + a row-major 3x4 camera-to-world matrix, 13
    /// columns) or ARCore lines (`timestamp_ns qx qy qz qw tx ty tz`, 8 columns). Both worlds
    /// are gravity-aligned with +Y up.
    pub fn load(path: &Path) -> Result<MotionProfile> {
        let text =
            ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_TEXT_FILE_BYTES)
                .map_err(io_err(path))?;
        let bad = |line: usize, reason: String| SynthError::Trajectory {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut samples: Vec<(f64, Point3<f64>, UnitQuaternion<f64>)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let vals: Vec<f64> = line
                .split_whitespace()
                .map(|t| {
                    t.parse::<f64>()
                        .map_err(|e| bad(line_no, format!("{t:?}: {e}")))
                })
                .collect::<Result<_>>()?;
            if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
                return Err(bad(line_no, format!("non-finite value {v}")));
            }
            let t_s = vals[0] * 1e-9;
            let (p, q) = match vals.len() {
                13 => {
                    let r = Matrix3::new(
                        vals[1], vals[2], vals[3], vals[5], vals[6], vals[7], vals[9], vals[10],
                        vals[11],
                    );
                    // Checked first: `Rotation3::from_matrix` never returns on some
                    // matrices that are not rotations (issue 16).
                    let q = ardet_core::conventions::rotation_from_matrix("rotation", &r)
                        .map_err(|e| bad(line_no, e.to_string()))?;
                    (Point3::new(vals[4], vals[8], vals[12]), q)
                }
                8 => {
                    let q = nalgebra::Quaternion::new(vals[4], vals[1], vals[2], vals[3]);
                    if q.norm() < 0.5 {
                        return Err(bad(line_no, "quaternion is not unit".into()));
                    }
                    (
                        Point3::new(vals[5], vals[6], vals[7]),
                        UnitQuaternion::from_quaternion(q),
                    )
                }
                n => {
                    return Err(bad(
                        line_no,
                        format!("{n} columns; expected 13 (ARKit) or 8 (ARCore)"),
                    ));
                }
            };
            ardet_core::limits::check_point("position", &[p.x, p.y, p.z])
                .map_err(|e| bad(line_no, e.to_string()))?;
            if let Some(last) = samples.last()
                && t_s <= last.0
            {
                return Err(bad(line_no, "timestamps are not increasing".into()));
            }
            samples.push((t_s, p, q));
        }
        if samples.len() < 2 || samples[samples.len() - 1].0 - samples[0].0 < 3.0 {
            return Err(bad(0, "needs at least 3 s of poses".into()));
        }
        // The span sets how many 1-s samples are kept: bounded before anything is allocated.
        let span_s = samples[samples.len() - 1].0 - samples[0].0;
        ardet_core::limits::check_duration("time span of the poses", span_s)
            .map_err(|e| bad(0, e.to_string()))?;

        // Nearest sample at each whole second.
        let t0 = samples[0].0;
        let n_s = (samples[samples.len() - 1].0 - t0).floor() as usize + 1;
        let mut j = 0;
        let mut at = Vec::with_capacity(n_s);
        for k in 0..n_s {
            let t = t0 + k as f64;
            while j + 1 < samples.len() && (samples[j + 1].0 - t).abs() <= (samples[j].0 - t).abs()
            {
                j += 1;
            }
            at.push(samples[j]);
        }
        let step_m: Vec<f64> = at.windows(2).map(|w| (w[1].1 - w[0].1).norm()).collect();
        let jitter_rad: Vec<f64> = at
            .windows(3)
            .map(|w| w[0].2.slerp(&w[2].2, 0.5).angle_to(&w[1].2))
            .collect();
        let mean_y = at.iter().map(|s| s.1.y).sum::<f64>() / at.len() as f64;
        let height_offset_m = at.iter().map(|s| s.1.y - mean_y).collect();
        Ok(MotionProfile {
            step_m,
            jitter_rad,
            height_offset_m,
        })
    }
}

/// The look-at rotation of an OpenCV camera at `eye` aiming at `target` (world +Y up), roll 0.
pub fn look_at(eye: &Point3<f64>, target: &Point3<f64>) -> Option<UnitQuaternion<f64>> {
    let f = (target - eye).try_normalize(1e-9)?;
    let x = f.cross(&Vector3::y()).try_normalize(1e-6)?;
    let y = f.cross(&x);
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_basis_unchecked(&[x, y, f]),
    ))
}

/// Generates a trajectory through `room` (which must hold at least one object).
pub fn generate(seed: u64, room: &Room, config: &TrajectoryConfig) -> Result<Vec<TrajectoryPose>> {
    config.validate()?;
    let motion = config
        .motion_file
        .as_deref()
        .map(MotionProfile::load)
        .transpose()?;
    let mut rng = SynthRng::derive(seed, 3);
    let targets: Vec<u32> = {
        let mut t: Vec<u32> = room
            .objects
            .iter()
            .filter(|o| o.category.is_some())
            .map(|o| o.id)
            .collect();
        if t.is_empty() {
            t = room.objects.iter().map(|o| o.id).collect();
        }
        // Fisher–Yates with the seeded generator.
        for i in (1..t.len()).rev() {
            t.swap(i, rng.below(i + 1));
        }
        t
    };
    if targets.is_empty() {
        return Err(SynthError::Generation {
            reason: "a trajectory needs at least one object to look at".into(),
        });
    }
    let [w, _, d] = room.size_m;
    let footprints: Vec<[f64; 4]> = room
        .objects
        .iter()
        .map(|o| {
            let mut f = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for p in &o.mesh.positions {
                let q = o.world_from_object * p;
                f = [f[0].min(q.x), f[1].min(q.z), f[2].max(q.x), f[3].max(q.z)];
            }
            f
        })
        .collect();
    let free = |x: f64, z: f64| {
        x > 0.35
            && x < w - 0.35
            && z > 0.35
            && z < d - 0.35
            && footprints
                .iter()
                .all(|f| x < f[0] - 0.25 || x > f[2] + 0.25 || z < f[1] - 0.25 || z > f[3] + 0.25)
    };
    let free_point = |rng: &mut SynthRng| {
        for _ in 0..400 {
            let (x, z) = (rng.range(0.0, w), rng.range(0.0, d));
            if free(x, z) {
                return (x, z);
            }
        }
        (0.5 * w, 0.5 * d)
    };
    // A spot 1.2–3 m from the aimed object, where a person steps to look at it.
    let near_point = |rng: &mut SynthRng, around: &Point3<f64>| {
        for _ in 0..200 {
            let a = rng.range(0.0, std::f64::consts::TAU);
            let r = rng.range(1.2, 3.0);
            let (x, z) = (around.x + r * a.cos(), around.z + r * a.sin());
            if free(x, z) {
                return Some((x, z));
            }
        }
        None
    };
    let n = rng.int_in(config.frames[0], config.frames[1]);
    let offset = rng.below(1 << 20);
    let base_h = rng.range(config.eye_height_m[0], config.eye_height_m[1]);
    let phase = rng.range(0.0, std::f64::consts::TAU);
    let speed = rng.range(config.speed_m_s[0], config.speed_m_s[1]);
    let first = room.objects[targets[0] as usize].centre();
    let (mut x, mut z) = near_point(&mut rng, &first).unwrap_or_else(|| free_point(&mut rng));
    let mut waypoint = (x, z);
    let mut target_idx = 0usize;
    let mut target_left = rng.int_in(config.frames_per_target[0], config.frames_per_target[1]);
    let mut hold = HoldMode::Landscape;
    let mut hold_roll = 0.0;
    let mut hold_left = 0usize;
    let mut previous: Option<UnitQuaternion<f64>> = None;
    let mut aim_offset = Vector3::zeros();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if hold_left == 0 {
            // A new segment changes how the phone is held (a repeat would be the same segment).
            let mut weights = config.hold_weights;
            let current = hold as usize;
            if i > 0
                && weights
                    .iter()
                    .enumerate()
                    .any(|(j, w)| j != current && *w > 0.0)
            {
                weights[current] = 0.0;
            }
            hold = HOLD_MODES[rng.weighted(&weights)];
            hold_roll = match hold {
                HoldMode::Portrait => std::f64::consts::FRAC_PI_2,
                HoldMode::Landscape => 0.0,
                HoldMode::LandscapeFlipped => std::f64::consts::PI,
                HoldMode::Tilted => {
                    let quadrant = rng.below(4) as f64 * std::f64::consts::FRAC_PI_2;
                    quadrant + rng.range(15f64.to_radians(), 75f64.to_radians())
                        - std::f64::consts::PI
                }
            };
            hold_left = rng.int_in(config.hold_segment_frames[0], config.hold_segment_frames[1]);
        }
        hold_left -= 1;
        if target_left == 0 {
            target_idx = (target_idx + 1) % targets.len();
            target_left = rng.int_in(config.frames_per_target[0], config.frames_per_target[1]);
            aim_offset =
                Vector3::new(rng.normal(), 0.5 * rng.normal(), rng.normal()) * config.aim_jitter_m;
            let centre = room.objects[targets[target_idx] as usize].centre();
            waypoint = near_point(&mut rng, &centre).unwrap_or(waypoint);
        }
        target_left -= 1;
        let target_obj = &room.objects[targets[target_idx] as usize];

        // Walk towards the waypoint.
        let (step, jitter_rad, dh) = match &motion {
            Some(m) => {
                let k = offset + i;
                (
                    m.step_m[k % m.step_m.len()],
                    m.jitter_rad[k % m.jitter_rad.len()],
                    m.height_offset_m[k % m.height_offset_m.len()],
                )
            }
            None => (
                speed / config.fps,
                config.jitter_deg.to_radians(),
                config.eye_height_wobble_m * (phase + 0.21 * i as f64).sin(),
            ),
        };
        if i > 0 {
            let (dx, dz) = (waypoint.0 - x, waypoint.1 - z);
            let dist = dx.hypot(dz);
            if dist <= step {
                (x, z) = waypoint;
                waypoint = near_point(&mut rng, &target_obj.centre())
                    .unwrap_or_else(|| free_point(&mut rng));
            } else if free(x + dx / dist * step, z + dz / dist * step) || !free(x, z) {
                x += dx / dist * step;
                z += dz / dist * step;
            } else {
                waypoint = free_point(&mut rng);
            }
        }
        let eye_h = (base_h + dh).clamp(config.eye_height_m[0], config.eye_height_m[1]);
        let eye = Point3::new(x, eye_h, z);
        let aim = target_obj.centre() + aim_offset;
        let level = look_at(&eye, &aim)
            .or(previous)
            .unwrap_or_else(UnitQuaternion::identity);
        previous = Some(level);
        let roll = hold_roll + rng.normal() * config.roll_wobble_deg.to_radians();
        let jitter = UnitQuaternion::from_scaled_axis(
            Vector3::new(rng.normal(), rng.normal(), 0.3 * rng.normal())
                * (jitter_rad / 2f64.sqrt()),
        );
        let rotation = level * jitter * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll);
        out.push(TrajectoryPose {
            timestamp_s: i as f64 / config.fps,
            world_from_camera: Isometry3::from_parts(Translation3::from(eye.coords), rotation),
            hold,
            target_object: target_obj.id,
        });
    }
    Ok(out)
}

/// The device roll θ = atan2(gx, gy) of a pose in a +Y-up world (gravity `(0, −1, 0)`):
/// [`ardet_orient::roll_from_gravity`] without a tilt threshold, 0 where it is undefined
/// (looking straight up or down).
pub fn true_roll(world_from_camera: &Isometry3<f64>) -> f64 {
    let g = world_from_camera
        .rotation
        .inverse_transform_vector(&Vector3::new(0.0, -1.0, 0.0));
    ardet_orient::roll_from_gravity(&g, 0.0).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::furniture::FurnitureLibrary;
    use crate::room::RoomConfig;

    fn traj_path(name: &str) -> PathBuf {
        PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/trajectories/"
        ))
        .join(name)
    }

    #[test]
    fn look_at_and_roll_conventions() {
        let eye = Point3::new(0.0, 1.5, 0.0);
        let q = look_at(&eye, &Point3::new(0.0, 1.5, -2.0)).unwrap();
        assert!((q * Vector3::z() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((q * Vector3::x() - Vector3::x()).norm() < 1e-12);
        assert!((q * Vector3::y() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        for deg in [0.0f64, 30.0, 90.0, -90.0, 179.0] {
            let pose = Isometry3::from_parts(
                Translation3::identity(),
                q * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians()),
            );
            assert!((true_roll(&pose) - deg.to_radians()).abs() < 1e-9, "{deg}");
        }
    }

    #[test]
    fn trajectories_meet_the_spec() {
        let lib = FurnitureLibrary::builtin();
        let mut holds = std::collections::BTreeSet::new();
        for seed in 0..3 {
            let room = Room::generate(seed, &lib, &RoomConfig::default()).unwrap();
            let t = generate(seed, &room, &TrajectoryConfig::default()).unwrap();
            assert!((60..=120).contains(&t.len()));
            let rolls: Vec<f64> = t.iter().map(|p| true_roll(&p.world_from_camera)).collect();
            // Modes and rolls agree: a landscape frame is near 0, a portrait frame near 90°.
            for (p, r) in t.iter().zip(&rolls) {
                match p.hold {
                    HoldMode::Landscape => assert!(r.abs() < 0.4, "{r}"),
                    HoldMode::Portrait => {
                        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 0.4, "{r}")
                    }
                    HoldMode::LandscapeFlipped => {
                        assert!(r.abs() > std::f64::consts::PI - 0.4, "{r}")
                    }
                    HoldMode::Tilted => assert!(
                        (r / std::f64::consts::FRAC_PI_2
                            - (r / std::f64::consts::FRAC_PI_2).round())
                        .abs()
                            > 0.05,
                        "{r}"
                    ),
                }
            }
            for (i, p) in t.iter().enumerate() {
                assert_eq!(p.timestamp_s, i as f64);
                let c = p.world_from_camera.translation.vector;
                assert!((1.2..=1.7).contains(&c.y), "{}", c.y);
                assert!(c.x > 0.0 && c.x < room.size_m[0] && c.z > 0.0 && c.z < room.size_m[2]);
                // Looks at its target: the target centre is in front of the camera.
                let target = room.objects[p.target_object as usize].centre();
                let in_cam = p.world_from_camera.inverse() * target;
                assert!(in_cam.z > 0.0);
                holds.insert(format!("{:?}", p.hold));
            }
            let t2 = generate(seed, &room, &TrajectoryConfig::default()).unwrap();
            assert_eq!(t, t2);
        }
        assert_eq!(holds.len(), 4, "{holds:?}");
    }

    #[test]
    fn real_phone_paths_load_and_drive_the_motion() {
        for name in [
            "ARKit_camera_pose.txt",
            "ARKit_camera_pose_LARR_letters.txt",
            "ARCore_sensor_pose.txt",
        ] {
            let m = MotionProfile::load(&traj_path(name)).unwrap();
            assert!(m.step_m.len() >= 20, "{name}: {}", m.step_m.len());
            let mean = m.step_m.iter().sum::<f64>() / m.step_m.len() as f64;
            assert!(mean > 0.01 && mean < 2.0, "{name}: {mean}");
            assert!(m.jitter_rad.iter().all(|j| j.is_finite() && *j < 1.5));
        }
        let lib = FurnitureLibrary::builtin();
        let room = Room::generate(1, &lib, &RoomConfig::default()).unwrap();
        let config = TrajectoryConfig {
            motion_file: Some(traj_path("ARCore_sensor_pose.txt")),
            ..TrajectoryConfig::default()
        };
        let t = generate(1, &room, &config).unwrap();
        assert!(t.len() >= 60);
    }

    #[test]
    fn bad_trajectory_files_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.txt");
        std::fs::write(&p, "# h\n1 0 0 0 1 0 0 0\n2 0 0 x\n").unwrap();
        let e = MotionProfile::load(&p).unwrap_err().to_string();
        assert!(e.contains(":3:"), "{e}");
    }
}
