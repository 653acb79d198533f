//! # ardet-rerun
//!
//! Logs what ardet sees and decides, frame by frame, to a [rerun](https://rerun.io) recording
//! (`.rrd`): the AR camera and its images, the upright virtual camera the detector saw, the
//! VIO points, every detection with every factor (`p = p_scale · p_map · p_l`, Eq. 9, and
//! the geometry `loc`, `d`, `(D_w, D_h)` of Eq. 1), the semantic map's superpoints and the
//! object stage's gravity-aligned 3D boxes. Open the file with the viewer of the same version,
//! `pip install rerun-sdk==0.36.3` then `rerun FILE.rrd`.
//!
//! The `ardet` command line logs with `--rerun FILE.rrd` when built with the `rerun` feature
//! (`cargo build --release --features rerun`); the facade re-exports this crate as
//! `ardet::rerun` behind its own `rerun` feature.
//!
//! ## Conventions
//!
//! - Timelines: `frame` (sequence: the frame index) and `time` (duration: the frame's capture
//!   time in seconds, where known). No `log_time` or `log_tick`.
//! - World: right-handed, +y up (static `ViewCoordinates` `RIGHT_HAND_Y_UP` on `world`), as
//!   ARCore, ARKit and ardet's synthetic and imported sessions; metres.
//! - Cameras: OpenCV (x right, y down, z forward: `RDF` on each `Pinhole`); each camera
//!   entity holds `Transform3D` = `world_from_camera` (rerun's parent-from-child) and the
//!   `Pinhole` of `K`, so its images and 2D boxes are shown in 2D and projected in 3D.
//! - Categories: class id = official COCO id; a static `AnnotationContext` at the root names
//!   all 80 and gives each the colour of ardet's PNG overlays.
//! - Values: rerun stores positions and pixels as `f32`; every factor and geometry value is
//!   also an `f64` `AnyValues` column (one value per box or point, null where absent), so it
//!   reads back exactly.
//!
//! ## Entity paths
//!
//! Relative to the session's root: the recording's root, or `<session>/` after
//! [`RerunLog::set_session`] (one tree per session when a recording holds several, e.g.
//! `room_00/world/camera`). The constants are in [`paths`].
//!
//! | path | archetypes | what it holds |
//! |---|---|---|
//! | `/` | `AnnotationContext` (static) | the 80 COCO categories: id, name, colour |
//! | `world` | `ViewCoordinates` (static) | the world's axes (+y up) |
//! | `world/camera` | `Transform3D`, `Pinhole` | the AR camera: `world_from_camera`, `K` (or, in `ardet replay`, only the camera centre) |
//! | `world/camera/image` | `Image` or `EncodedImage` | the original image (RGB8, or JPEG/PNG bytes: `ardet`'s commands log JPEG) |
//! | `world/camera/detections` | `LineStrips2D` | the detections mapped back into the original image (rotated boxes), labelled `name p` |
//! | `world/camera/gt` | `Boxes2D` | ground truth of the original view |
//! | `world/upright` | `Transform3D`, `Pinhole` | the upright virtual camera (`UprightView`): `world_from_virtual`, `K'` and canvas size |
//! | `world/upright/image` | `Image` or `EncodedImage` | the upright image the detector saw |
//! | `world/upright/detections` | `Boxes2D`, `AnyValues` | every detection in upright pixels, labelled `name p`; `label`, `p`, `p_l`, `p_scale`, `p_map`, `loc`, `d_m`, `size_m`, `n_points`, `object` per box |
//! | `world/upright/gt` | `Boxes2D` | ground truth of the upright view |
//! | `world/points` | `Points3D` | the frame's VIO points |
//! | `world/detections` | `Points3D`, `AnyValues` | the detections with geometry at `loc`, the same columns and `det` (index in the frame) |
//! | `world/superpoints` | `Points3D`, `AnyValues` | the map's superpoints (class id = best label); `superpoint`, `label`, `score`, `views`, `last_seen` |
//! | `world/objects` | `Boxes3D`, `AnyValues` | the objects' gravity-aligned boxes, labelled `#id name`; `id`, `label`, `state`, `score`, `center`, `size`, `yaw`, `views` |
//!
//! Every per-frame entity is logged each frame (empty when there is nothing), so the viewer
//! never shows a stale box at a later frame.
//!
//! ## Files appear whole
//!
//! [`RerunLog::create`] checks the path (`.rrd`, an existing folder) before anything is
//! written and streams to a hidden temporary file beside it; [`RerunLog::finish`] flushes
//! the SDK (`flush_blocking`), lets the file sink write its footer, fsyncs and renames.
//! Dropping the log unfinished removes the temporary file.
//!
//! ## Determinism
//!
//! The recording id is the caller's ([`recording_id`] hashes the command's inputs), there is
//! no `log_time` timeline and no recording start time, and chunks are cut by size only, so the
//! same calls give the same data. What remains nondeterministic is rerun's own: every row and
//! chunk carries a time-based random id (`RowId`, `ChunkId`), the blueprint store gets a
//! random id, and the SDK's asynchronous pipeline may write chunks in another order, so two
//! runs' files differ in bytes but not in content (`rerun rrd compare --unordered` finds them
//! equal).
//!
//! ## Viewer layout
//!
//! [`RerunLog::finish`] also sends a default blueprint: one tab per session, each with the 3D
//! `world` beside the 2D views of `world/camera` and `world/upright` (images, boxes, ground
//! truth). The recording is named after the file's stem.
//!
//! ```
//! use ardet_core::nalgebra::{Isometry3, Point3, Vector3};
//! use ardet_core::{ArFrame, BBox, Category, FrameOutput, FusedDetection, Gravity, Intrinsics, UprightView};
//! use ardet_rerun::{RerunLog, recording_id};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("session.rrd");
//! let mut log = RerunLog::create(&path, &recording_id(&["example"]))?;
//! log.set_session(Some("room_00"))?;
//!
//! let points = [Point3::new(0.0, 0.0, 2.0), Point3::new(0.1, -0.2, 2.1)];
//! let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
//! let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::y()))
//!     .with_index(0)
//!     .with_points(&points);
//! log.log_frame(&frame)?; // world/camera, world/points (at frame 0, time 0 s)
//! let chair = FusedDetection {
//!     bbox: BBox::new(100.0, 80.0, 220.0, 300.0)?,
//!     label: Category::from_name("chair")?,
//!     p: 0.56,
//!     p_l: 0.8,
//!     p_scale: 1.0,
//!     p_map: 0.7,
//!     geometry: None,
//!     object: None,
//! };
//! let output = FrameOutput { upright: Some(UprightView::identity(&frame)), detections: vec![chair] };
//! log.log_output(&output, None)?; // world/upright, world/upright/detections, …
//!
//! assert_eq!(log.finish()?, path);
//! assert!(path.is_file());
//! assert_eq!(std::fs::read_dir(dir.path())?.count(), 1); // no temporary file left
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod archetypes;
mod error;
mod log;
pub mod paths;

pub use archetypes::DetectionFactors;
pub use error::RerunError;
pub use log::{APPLICATION_ID, RerunLog, check_path, recording_id};
/// The rerun SDK this crate logs with (0.36.3), for logging more through
/// [`RerunLog::stream`].
pub use rerun as sdk;
