//! # ardet-session
//!
//! The on-disk format of AR sessions, shared by real recordings (`ardet import`), the
//! synthetic generator (`ardet synth`), the experiment harness and `ardet detect`:
//!
//! - [`session`]: a session folder — `session.json` (intrinsics, conventions, objects),
//!   `frames.jsonl` (pose, gravity, points, image and depth paths, synthetic truth) — its
//!   versioned reader and writer ([`Session::read`], [`Session::write`]);
//! - [`coco`]: the COCO ground truth of each view (`gt_original.json`, `gt_upright.json`),
//!   [`gt`]: its instances;
//! - [`detections`]: `detections.jsonl`, a detector's recorded output per frame and view,
//!   and the [`RecordedDetector`] that replays it as an [`ardet_core::Detector`];
//! - [`image`]: RGB8 images and metric depth maps with their PNG (and JPEG) files;
//! - [`draw`]: boxes and labels drawn on images (the overlays of `ardet synth overlay` and
//!   `ardet detect`), and the upright warp of a render;
//! - [`format`](mod@format): file names, the format version and the rule that every path in a session
//!   stays inside its folder.
//!
//! The format is specified in `docs/spec.md` (§6, "Session files"). Readers reject a wrong
//! format name or version, a truncated line, a missing field, a non-finite or ill-typed
//! number, naming the file, the line and the field.
//!
//! ```
//! use ardet_session::{Session, View, detections::RecordedDetections};
//! let dir = tempfile::tempdir()?;
//! let mut recorded = RecordedDetections::default();
//! recorded.insert(View::Upright, 0, vec![]);
//! recorded.write(dir.path())?;
//! let back = RecordedDetections::read(dir.path())?;
//! assert!(back.has_view(View::Upright) && !back.has_view(View::Original));
//! // A folder without session.json is not a session, and the error says which file.
//! let e = Session::read(dir.path(), false).unwrap_err().to_string();
//! assert!(e.contains("session.json"), "{e}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod coco;
pub mod detections;
pub mod draw;
pub mod error;
pub mod format;
pub mod gt;
pub mod image;
mod json;
mod lines;
mod model;
pub mod session;

pub use ardet_core::View;
pub use detections::{RecordedDetections, RecordedDetector};
pub use error::{Result, SessionError};
pub use format::{
    FORMAT_NAME, FORMAT_VERSION, depth_file_name, image_file_name, unsafe_relative_path,
};
pub use gt::{FrameGt, GtInstance};
pub use image::{DepthMap, RgbImage};
pub use model::{FrameTruth, HoldMode, ObjectInfo, SessionFrame};
pub use session::Session;
