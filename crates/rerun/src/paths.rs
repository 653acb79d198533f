//! The entity paths and timelines of an ardet recording (the table in the crate docs).
//!
//! Every path is relative to the session's root: the recording's root, or `<session>/` once
//! [`crate::RerunLog::set_session`] named one (several sessions in one recording).

/// Timeline of frame indices (sequence).
pub const FRAME_TIMELINE: &str = "frame";
/// Timeline of the frames' capture times, seconds (duration), where known.
pub const TIME_TIMELINE: &str = "time";

/// The world (static `ViewCoordinates`: right-handed, +y up, as ARCore, ARKit and synthetic
/// sessions).
pub const WORLD: &str = "world";
/// The AR camera: `Transform3D` (`world_from_camera`) and `Pinhole` (`K`, OpenCV RDF).
pub const CAMERA: &str = "world/camera";
/// The original image (RGB).
pub const CAMERA_IMAGE: &str = "world/camera/image";
/// The detections mapped back into the original image (`LineStrips2D`: rotated boxes).
pub const CAMERA_DETECTIONS: &str = "world/camera/detections";
/// Ground truth of the original view (`Boxes2D`).
pub const CAMERA_GT: &str = "world/camera/gt";
/// The upright virtual camera (`UprightView`): `Transform3D` (`world_from_virtual`) and
/// `Pinhole` (`K'`, canvas size).
pub const UPRIGHT: &str = "world/upright";
/// The upright image the detector saw (RGB).
pub const UPRIGHT_IMAGE: &str = "world/upright/image";
/// Every detection (`Boxes2D` in upright pixels) with every factor (`AnyValues`).
pub const UPRIGHT_DETECTIONS: &str = "world/upright/detections";
/// Ground truth of the upright view (`Boxes2D`).
pub const UPRIGHT_GT: &str = "world/upright/gt";
/// The frame's VIO points (`Points3D`).
pub const POINTS: &str = "world/points";
/// Detections with geometry at their `loc` (`Points3D`) with every factor (`AnyValues`).
pub const DETECTIONS_3D: &str = "world/detections";
/// The semantic map's superpoints (`Points3D`, coloured by their best label).
pub const SUPERPOINTS: &str = "world/superpoints";
/// The object stage's objects (`Boxes3D`, gravity-aligned).
pub const OBJECTS: &str = "world/objects";
