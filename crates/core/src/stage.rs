//! The six stage traits of spec §4 and their no-op implementations for `()`.
//!
//! Each trait has one required method. [`crate::Pipeline`] calls them in this order for every
//! frame: [`Orientation::upright`], [`Detector::detect`], [`ScaleFilter::assess`],
//! [`SemanticMap::observe`], [`Fuser::fuse`] once per detection, then
//! [`ObjectStage::associate`] on the frame's fused detections. Implementations may keep
//! state between frames (`&mut self`); frames arrive in session order.

use nalgebra::Point3;

use crate::category::Category;
use crate::detection::{Detection, FusedDetection, Geometry, ScaleAssessment, UprightView};
use crate::error::Result;
use crate::frame::ArFrame;

/// Chooses the upright virtual camera for a frame (paper §3.1).
///
/// Call protocol: called once per frame, before the detector, with a validated frame. It must
/// not fail on a valid frame (an undefined roll keeps the previous one) and must return an
/// invertible `upright_from_original`.
pub trait Orientation {
    /// The virtual camera the detector should see the frame through.
    fn upright(&mut self, frame: &ArFrame<'_>) -> Result<UprightView>;
}

/// Identity: the detector sees the original image.
impl Orientation for () {
    fn upright(&mut self, frame: &ArFrame<'_>) -> Result<UprightView> {
        Ok(UprightView::identity(frame))
    }
}

/// What a [`Detector`] sees.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct DetectContext<'f, 'a> {
    /// The frame, with the original image if there is one.
    pub frame: &'f ArFrame<'a>,
    /// The virtual camera to detect in: warp the original image through
    /// `upright.upright_from_original` and return boxes in `upright.intrinsics`' pixel frame.
    pub upright: &'f UprightView,
}

impl<'f, 'a> DetectContext<'f, 'a> {
    /// A context for one frame.
    pub fn new(frame: &'f ArFrame<'a>, upright: &'f UprightView) -> Self {
        DetectContext { frame, upright }
    }
}

/// A 2D object detector.
///
/// Call protocol: `out` arrives empty; push every detection in the upright frame's pixels with
/// `p_l ∈ [0, 1]`. [`crate::Pipeline`] rejects non-finite boxes and out-of-range scores.
pub trait Detector {
    /// Detects objects in the frame as seen through `ctx.upright`.
    fn detect(&mut self, ctx: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()>;
}

/// Detects nothing.
impl Detector for () {
    fn detect(&mut self, _ctx: &DetectContext<'_, '_>, _out: &mut Vec<Detection>) -> Result<()> {
        Ok(())
    }
}

/// What a [`ScaleFilter`] sees.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct ScaleContext<'f, 'a> {
    /// The frame, with its world points.
    pub frame: &'f ArFrame<'a>,
    /// The camera the detection boxes live in.
    pub upright: &'f UprightView,
}

impl<'f, 'a> ScaleContext<'f, 'a> {
    /// A context for one frame.
    pub fn new(frame: &'f ArFrame<'a>, upright: &'f UprightView) -> Self {
        ScaleContext { frame, upright }
    }
}

/// Measures each detection's metric geometry and judges whether its size is plausible
/// (paper §3.2).
///
/// Call protocol: `out` arrives empty; push exactly one [`ScaleAssessment`] per detection, in
/// the same order. The geometry it measures is what the semantic map uses, so a filter that
/// should not penalise (an ablation without SF) still measures, with `p_scale = 1`.
pub trait ScaleFilter {
    /// Assesses every detection of the frame.
    fn assess(
        &mut self,
        ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> Result<()>;
}

/// Keeps everything with `p_scale = 1` and measures nothing (so the map sees no geometry).
impl ScaleFilter for () {
    fn assess(
        &mut self,
        _ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> Result<()> {
        out.extend(detections.iter().map(|_| ScaleAssessment::KEEP));
        Ok(())
    }
}

/// What a [`SemanticMap`] sees for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MapContext {
    /// Frame index within the session.
    pub frame_index: u64,
    /// The camera centre `c` in the world.
    pub camera_center: Point3<f64>,
}

impl MapContext {
    /// A context for one frame.
    pub fn new(frame_index: u64, camera_center: Point3<f64>) -> Self {
        MapContext {
            frame_index,
            camera_center,
        }
    }
}

/// One detection as the semantic map sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapObservation {
    /// Label `l`.
    pub label: Category,
    /// Detector probability `p_l`.
    pub p_l: f64,
    /// `loc`, `d`, size; `None` when the box held too few points.
    pub geometry: Option<Geometry>,
}

/// An online semantic map that accumulates multi-view evidence and scores detections
/// (paper §3.3).
///
/// Call protocol: once per frame with all of that frame's observations in detector order; push
/// exactly one `p_map` per observation, in that same order. The implementation decides the
/// processing order within the frame (the paper's: descending `p_l`).
pub trait SemanticMap {
    /// Updates the map with a frame's observations and scores each of them.
    fn observe(
        &mut self,
        ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> Result<()>;
}

/// No map: `p_map = 1` for every detection.
impl SemanticMap for () {
    fn observe(
        &mut self,
        _ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> Result<()> {
        p_map.extend(observations.iter().map(|_| 1.0));
        Ok(())
    }
}

/// The factors a [`Fuser`] combines for one detection.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Factors {
    /// Detector probability `p_l`.
    pub p_l: f64,
    /// Scale factor `p_scale`.
    pub p_scale: f64,
    /// Map factor `p_map`.
    pub p_map: f64,
}

impl Factors {
    /// The three factors of one detection.
    pub fn new(p_l: f64, p_scale: f64, p_map: f64) -> Self {
        Factors {
            p_l,
            p_scale,
            p_map,
        }
    }
}

/// Combines the factors into the final probability `p` (paper §3.4).
///
/// Call protocol: called once per detection, after the map; must return a value in `[0, 1]`.
pub trait Fuser {
    /// The final probability of `detection`.
    fn fuse(&self, detection: &Detection, factors: &Factors) -> f64;
}

/// The detector's probability, unchanged: `p = p_l`.
impl Fuser for () {
    fn fuse(&self, _detection: &Detection, factors: &Factors) -> f64 {
        factors.p_l
    }
}

/// What an [`ObjectStage`] sees for one frame.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct ObjectContext<'f, 'a> {
    /// The frame: its index, camera pose and intrinsics.
    pub frame: &'f ArFrame<'a>,
    /// The camera the detection boxes live in.
    pub upright: &'f UprightView,
}

impl<'f, 'a> ObjectContext<'f, 'a> {
    /// A context for one frame.
    pub fn new(frame: &'f ArFrame<'a>, upright: &'f UprightView) -> Self {
        ObjectContext { frame, upright }
    }
}

/// Associates the fused detections of each frame with persistent 3D object instances (spec
/// §5.5): the optional last stage, after the fuser.
///
/// Call protocol: once per frame with all of that frame's fused detections in detector
/// order, each arriving with `object = None`. The stage may set each detection's `object`
/// and may re-score `p` (an object-evidence fuser), keeping `p ∈ [0, 1]`; it must not change
/// anything else, nor the number or order of the detections. [`crate::Pipeline`] checks
/// that every `p` stays a probability.
pub trait ObjectStage {
    /// Associates (and possibly re-scores) the detections of one frame.
    fn associate(
        &mut self,
        ctx: &ObjectContext<'_, '_>,
        detections: &mut [FusedDetection],
    ) -> Result<()>;
}

/// No object stage: detections keep `object = None` and their `p` (the paper's pipeline).
impl ObjectStage for () {
    fn associate(
        &mut self,
        _ctx: &ObjectContext<'_, '_>,
        _detections: &mut [FusedDetection],
    ) -> Result<()> {
        Ok(())
    }
}

macro_rules! forward_impls {
    ($($ty:ty),*) => {$(
        impl<T: Orientation + ?Sized> Orientation for $ty {
            fn upright(&mut self, frame: &ArFrame<'_>) -> Result<UprightView> {
                (**self).upright(frame)
            }
        }
        impl<T: Detector + ?Sized> Detector for $ty {
            fn detect(&mut self, ctx: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()> {
                (**self).detect(ctx, out)
            }
        }
        impl<T: ScaleFilter + ?Sized> ScaleFilter for $ty {
            fn assess(&mut self, ctx: &ScaleContext<'_, '_>, detections: &[Detection], out: &mut Vec<ScaleAssessment>) -> Result<()> {
                (**self).assess(ctx, detections, out)
            }
        }
        impl<T: SemanticMap + ?Sized> SemanticMap for $ty {
            fn observe(&mut self, ctx: &MapContext, observations: &[MapObservation], p_map: &mut Vec<f64>) -> Result<()> {
                (**self).observe(ctx, observations, p_map)
            }
        }
        impl<T: Fuser + ?Sized> Fuser for $ty {
            fn fuse(&self, detection: &Detection, factors: &Factors) -> f64 {
                (**self).fuse(detection, factors)
            }
        }
        impl<T: ObjectStage + ?Sized> ObjectStage for $ty {
            fn associate(&mut self, ctx: &ObjectContext<'_, '_>, detections: &mut [FusedDetection]) -> Result<()> {
                (**self).associate(ctx, detections)
            }
        }
    )*};
}

forward_impls!(Box<T>, &mut T);

/// `Option<T>` of any stage: `Some(stage)` runs it, `None` behaves exactly as the stage's
/// `()` no-op (identity orientation, no detections, [`ScaleAssessment::KEEP`], `p_map = 1`,
/// `p = p_l`, no object) — a stage switched on or off at run time without a second type, like tower's
/// `option_layer`.
///
/// ```
/// use ardet_core::{Fuser, Factors, Detection, BBox, Category};
/// let d = Detection { bbox: BBox::new(0.0, 0.0, 1.0, 1.0)?, label: Category::from_name("cup")?, p_l: 0.6 };
/// let off: Option<()> = None;
/// assert_eq!(off.fuse(&d, &Factors::new(0.6, 0.5, 0.5)), 0.6);
/// # Ok::<(), ardet_core::Error>(())
/// ```
impl<T: Orientation> Orientation for Option<T> {
    fn upright(&mut self, frame: &ArFrame<'_>) -> Result<UprightView> {
        match self {
            Some(stage) => stage.upright(frame),
            None => ().upright(frame),
        }
    }
}

impl<T: Detector> Detector for Option<T> {
    fn detect(&mut self, ctx: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()> {
        match self {
            Some(stage) => stage.detect(ctx, out),
            None => ().detect(ctx, out),
        }
    }
}

impl<T: ScaleFilter> ScaleFilter for Option<T> {
    fn assess(
        &mut self,
        ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> Result<()> {
        match self {
            Some(stage) => stage.assess(ctx, detections, out),
            None => ().assess(ctx, detections, out),
        }
    }
}

impl<T: SemanticMap> SemanticMap for Option<T> {
    fn observe(
        &mut self,
        ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> Result<()> {
        match self {
            Some(stage) => stage.observe(ctx, observations, p_map),
            None => ().observe(ctx, observations, p_map),
        }
    }
}

impl<T: Fuser> Fuser for Option<T> {
    fn fuse(&self, detection: &Detection, factors: &Factors) -> f64 {
        match self {
            Some(stage) => stage.fuse(detection, factors),
            None => ().fuse(detection, factors),
        }
    }
}

impl<T: ObjectStage> ObjectStage for Option<T> {
    fn associate(
        &mut self,
        ctx: &ObjectContext<'_, '_>,
        detections: &mut [FusedDetection],
    ) -> Result<()> {
        match self {
            Some(stage) => stage.associate(ctx, detections),
            None => ().associate(ctx, detections),
        }
    }
}
