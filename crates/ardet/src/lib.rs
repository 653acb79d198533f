//! # ardet
//!
//! Makes any off-the-shelf 2D object detector better inside a mobile AR session, using what the
//! AR framework already knows: camera pose, gravity, intrinsics and sparse metric points
//! (Li et al., "Object Detection in the Context of Mobile Augmented Reality", ISMAR 2020).
//!
//! This facade re-exports the core data model and stage traits ([`core`]) and the paper's
//! stages ([`orient`], [`scale`], [`map`], [`fuse`]), and wires them into ready pipelines:
//! [`paper::paper_pipeline`], with each stage switchable for ablations. With the `rerun`
//! feature, `ardet::rerun` (the `ardet-rerun` crate) logs everything to a rerun recording.
//!
//! ```
//! use ardet::core::{ArFrame, BBox, Category, DetectContext, Detection, Detector, Gravity, Intrinsics};
//! use ardet::core::nalgebra::{Isometry3, Point3, Vector3};
//! use ardet::paper::{PaperConfig, paper_pipeline};
//!
//! /// Stands in for a DNN: one chair in the middle of the upright image.
//! struct OneChair;
//! impl Detector for OneChair {
//!     fn detect(&mut self, ctx: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> ardet::core::Result<()> {
//!         let k = ctx.upright.intrinsics;
//!         let (cx, cy) = (k.cx, k.cy);
//!         out.push(Detection { bbox: BBox::new(cx - 60.0, cy - 80.0, cx + 60.0, cy + 80.0)?, label: Category::from_name("chair")?, p_l: 0.7 });
//!         Ok(())
//!     }
//! }
//!
//! let mut pipeline = paper_pipeline(OneChair, PaperConfig::default())?;
//! // A 0.5 m x 0.8 m patch of points 2.5 m in front of a level camera.
//! let points: Vec<Point3<f64>> = (0..25).map(|i| Point3::new(-0.1 + 0.05 * (i % 5) as f64, -0.2 + 0.1 * (i / 5) as f64, 2.5)).collect();
//! let frame = ArFrame::new(Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?, Isometry3::identity(), Gravity::InCamera(Vector3::y()))
//!     .with_points(&points);
//! let out = pipeline.run(&frame)?;
//! let chair = &out.detections[0];
//! assert!(chair.geometry.is_some());           // the box held enough points
//! assert!(chair.p <= chair.p_l);               // p = p_scale · p_map · p_l
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod conformance;
pub mod paper;
pub mod state;

pub use ardet_core as core;
pub use ardet_core::{
    ArFrame, BBox, Category, Detection, Detector, FrameOutput, FusedDetection, Fuser, Gravity,
    Intrinsics, Orientation, Pipeline, ScaleFilter, SemanticMap,
};
pub use ardet_fuse as fuse;
pub use ardet_map as map;
pub use ardet_objects as objects;
pub use ardet_orient as orient;
/// Rerun logging of frames, detections with every factor, the map and the objects (feature
/// `rerun`): [`ardet_rerun::RerunLog`].
#[cfg(feature = "rerun")]
pub use ardet_rerun as rerun;
pub use ardet_scale as scale;
