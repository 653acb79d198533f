//! # ardet
//!
//! Makes any off-the-shelf 2D object detector better inside a mobile AR session, using what the
//! AR framework already knows: camera pose, gravity, intrinsics and sparse metric points
//! (Li et al., "Object Detection in the Context of Mobile Augmented Reality", ISMAR 2020).
//!
//! This facade re-exports the core data model and stage traits ([`core`]).
#![deny(missing_docs)]

pub use ardet_core as core;
pub use ardet_core::{
    ArFrame, BBox, Category, Detection, Detector, FrameOutput, FusedDetection, Fuser, Gravity,
    Intrinsics, Orientation, Pipeline, ScaleFilter, SemanticMap,
};
