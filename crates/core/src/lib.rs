//! # ardet-core
//!
//! The small core of [ardet](https://example.invalid/ardet): the data model of an AR frame,
//! coordinate conventions, the 80 COCO categories, the six stage traits and the
//! [`Pipeline`] that composes them. A consumer depends on this crate alone to write a stage of
//! their own; the paper's stages live in `ardet-orient`, `ardet-scale`, `ardet-map` and
//! `ardet-fuse`, and the facade crate `ardet` wires them together.
//!
//! Conventions (spec §3): metres, seconds and radians; the OpenCV camera frame (x right,
//! y down, z forward); pixel (0,0) is the top-left pixel's corner; poses are
//! `world_from_camera`; gravity points down. [`from_arcore`] and [`from_arkit`] convert the
//! OpenGL-camera matrices those frameworks hand over.
//!
//! ```
//! use ardet_core::{ArFrame, BBox, Category, DetectContext, Detection, Detector, Gravity, Intrinsics, Pipeline};
//! use ardet_core::{ScaleAssessment, ScaleContext, ScaleFilter};
//! use nalgebra::Isometry3;
//!
//! struct OneCup;
//! impl Detector for OneCup {
//!     fn detect(&mut self, _: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> ardet_core::Result<()> {
//!         out.push(Detection { bbox: BBox::new(100.0, 100.0, 140.0, 150.0)?, label: Category::from_name("cup")?, p_l: 0.6 });
//!         Ok(())
//!     }
//! }
//!
//! /// Halves the score of every box smaller than 2,500 px².
//! struct MinArea;
//! impl ScaleFilter for MinArea {
//!     fn assess(&mut self, _: &ScaleContext<'_, '_>, dets: &[Detection], out: &mut Vec<ScaleAssessment>) -> ardet_core::Result<()> {
//!         out.extend(dets.iter().map(|d| ScaleAssessment {
//!             p_scale: if d.bbox.area() < 2500.0 { 0.5 } else { 1.0 },
//!             geometry: None,
//!         }));
//!         Ok(())
//!     }
//! }
//!
//! struct Product;
//! impl ardet_core::Fuser for Product {
//!     fn fuse(&self, _: &Detection, f: &ardet_core::Factors) -> f64 { f.p_l * f.p_scale * f.p_map }
//! }
//!
//! let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
//! let frame = ArFrame::new(k, Isometry3::identity(), Gravity::arcore_world());
//! let mut pipeline = Pipeline::new().with_detector(OneCup).with_scale_filter(MinArea).with_fuser(Product);
//! let out = pipeline.run(&frame)?;
//! assert_eq!(out.detections[0].p, 0.3);
//! # Ok::<(), ardet_core::Error>(())
//! ```
#![deny(missing_docs)]

mod bbox;
mod camera;
mod category;
pub mod conventions;
mod detection;
mod error;
mod frame;
pub mod hash;
mod image;
pub mod limits;
mod pipeline;
mod scale_range;
mod stage;
mod view;

pub use bbox::BBox;
pub use camera::Intrinsics;
pub use category::Category;
pub use conventions::{ArMatrix, from_arcore, from_arkit};
pub use detection::{Detection, FusedDetection, Geometry, ObjectId, ScaleAssessment, UprightView};
pub use error::{Error, Result, StageKind};
pub use frame::{ArFrame, DepthView, Gravity};
pub use image::{
    ImageView, PixelFormat, Pixels, Plane, YUV_SHIFT, YuvCoefficients, YuvColor, YuvMatrix,
    YuvRange,
};
pub use pipeline::{BoxedPipeline, FrameOutput, Pipeline};
pub use scale_range::{ScaleRange, ScaleTable};
pub use stage::{
    DetectContext, Detector, Factors, Fuser, MapContext, MapObservation, ObjectContext,
    ObjectStage, Orientation, ScaleContext, ScaleFilter, SemanticMap,
};
pub use view::View;

/// Re-exported so that consumers use the same `nalgebra` as the stage traits.
pub use nalgebra;
