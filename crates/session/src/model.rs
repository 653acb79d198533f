//! The data model of one frame of a session: the pose, gravity, points, image and depth
//! map, what only a simulator knows (`FrameTruth`, `HoldMode`), and the room's objects.
//! `crate::session` reads and writes it.

use ardet_core::{Category, Gravity, Intrinsics};
use nalgebra::{Isometry3, Point3, Vector3};

use crate::image::{DepthMap, RgbImage};

/// How the user held the phone (recorded per synthetic frame in `truth.hold`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoldMode {
    /// θ ≈ 90°.
    Portrait = 0,
    /// θ ≈ 0°.
    Landscape,
    /// θ ≈ 180°.
    LandscapeFlipped,
    /// θ at least 15° from any multiple of 90°.
    Tilted,
}

/// What only a simulator knows about a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// True pose in the true (room) world.
    pub world_from_camera: Isometry3<f64>,
    /// The drift: VIO world from true world.
    pub vio_from_true: Isometry3<f64>,
    /// True roll θ = atan2(gx, gy) of the true gravity in the camera (what the detector's
    /// roll-dependent misses depend on).
    pub roll_rad: f64,
    /// True gravity direction in the camera frame.
    pub gravity_in_camera: Vector3<f64>,
    /// How the phone is held.
    pub hold: HoldMode,
    /// Roll θ of the upright view `gt_upright` is labelled in: what the orientation stage
    /// (`ardet_orient::GravityOrientation`, default threshold) computes from the recorded noisy
    /// gravity, with its hold rule — the frame the pipeline's detector sees, as the paper
    /// labelled its rotation-corrected images. `roll_rad − upright_roll_rad` is the residual roll
    /// of the content in that view.
    pub upright_roll_rad: f64,
    /// `K'` and canvas size of the upright view (the frame of `gt_upright`).
    pub upright_intrinsics: Intrinsics,
}

/// One frame of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionFrame {
    /// Frame index.
    pub index: u64,
    /// Capture time, seconds.
    pub timestamp_s: f64,
    /// The tracker's pose estimate (VIO world, OpenCV camera).
    pub world_from_camera: Isometry3<f64>,
    /// The gravity the pipeline uses (noisy, camera frame for synthetic sessions).
    pub gravity: Gravity,
    /// The tracker's sparse points of this frame, VIO world.
    pub points_in_world: Vec<Point3<f64>>,
    /// Image path relative to the session folder, when there is an image file.
    pub image_path: Option<String>,
    /// The image, when loaded or rendered.
    pub image: Option<RgbImage>,
    /// Depth map path relative to the session folder (written as
    /// [`depth_file_name`](crate::depth_file_name) when `depth` is set and this is `None`).
    pub depth_path: Option<String>,
    /// The depth map, when the frame has one (always loaded by [`Session::read`](crate::Session::read)).
    pub depth: Option<DepthMap>,
    /// Simulator truth (synthetic sessions only).
    pub truth: Option<FrameTruth>,
}

/// One object of a synthetic room.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInfo {
    /// Object id (as in [`crate::GtInstance::object_id`]).
    pub id: u32,
    /// Model name.
    pub name: String,
    /// COCO category, `None` for clutter.
    pub category: Option<Category>,
    /// `[width, depth, height]`, metres.
    pub extent_m: [f64; 3],
    /// Pose in the true world.
    pub world_from_object: Isometry3<f64>,
}
