//! # ardet-realdata
//!
//! Real RGB-D frames with metric ground truth as ardet sessions: the realdata folder beside
//! the project (`../shared/realdata`: 5 SUN RGB-D frames, 3 posed ScanNet frames of
//! `scene0000_00`; research-only data that never enters the repository) is read strictly
//! ([`source`]) and written as ordinary session folders ([`mod@import`], the
//! [`ardet_session::session`] format with depth maps and a `dataset` tag) plus an
//! `annotations.json` sidecar with every object's metric truth ([`annotations`]).
//!
//! - [`source`]: the realdata files (`index.json`, `*.frame.json`, `scene.json`, `f32` arrays);
//!   every error names the file and the field.
//! - [`mod@import`]: one session per scene (each SUN RGB-D frame alone; the ScanNet scan's 3
//!   frames together), +z-up dataset worlds turned into ardet's +y-up world, JPEGs copied,
//!   points (all or sampled), quarter-resolution depth maps, COCO ground truth in the original
//!   and upright views.
//! - [`geometry`]: the world change, box corners, apparent width, the ellipse rule, z-buffers.
//! - [`annotations`]: the typed `annotations.json` reader and writer.
//!
//! The command line is `ardet import realdata ../shared/realdata --out DIR` (or `sunrgbd`,
//! `scannet` for one data set).
//!
//! ```no_run
//! use ardet_realdata::import::{ImportOptions, PointsChoice, import};
//! use ardet_realdata::source::Dataset;
//! use ardet_session::Session;
//! use std::path::Path;
//!
//! let options = ImportOptions { points: PointsChoice::Sample(300), seed: 0 };
//! let written = import(Path::new("../shared/realdata"), Dataset::All, options, Path::new("real"))?;
//! for s in &written {
//!     let session = Session::read(&s.dir, false)?;
//!     let frame = session.frames[0].ar_frame(&session.intrinsics)?;
//!     assert_eq!(frame.points_in_world.len(), 300);
//!     assert!(frame.depth.is_some());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The world change and the depth camera:
//!
//! ```
//! use ardet_realdata::geometry::{ardet_from_dataset, quarter_intrinsics};
//! use nalgebra::Vector3;
//!
//! let m = ardet_from_dataset();
//! assert_eq!(m * Vector3::z(), Vector3::y()); // the datasets' up is ardet's up
//! assert_eq!(m.determinant(), 1.0);
//! let k = ardet_core::Intrinsics::new(529.5, 529.5, 364.5, 264.5, 730, 530)?;
//! let k_d = quarter_intrinsics(&k);
//! assert_eq!((k_d.width, k_d.height, k_d.cx), (182, 132, 91.125));
//! # Ok::<(), ardet_core::Error>(())
//! ```
#![deny(missing_docs)]

pub mod annotations;
pub mod error;
pub mod geometry;
pub mod import;
pub mod source;
pub mod study;

pub use error::{RealdataError, Result};
pub use import::{ImportOptions, ImportedSession, PointsChoice, import};
pub use source::Dataset;
