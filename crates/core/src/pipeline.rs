//! [`Pipeline`]: spec §4's flow over any implementations of the six stages.

use crate::detection::{Detection, FusedDetection, ScaleAssessment, UprightView};
use crate::error::{Error, Result, StageKind};
use crate::frame::ArFrame;
use crate::stage::{
    DetectContext, Detector, Factors, Fuser, MapContext, MapObservation, ObjectContext,
    ObjectStage, Orientation, ScaleContext, ScaleFilter, SemanticMap,
};

/// The result of one frame.
#[derive(Debug, Clone, Default)]
pub struct FrameOutput {
    /// The virtual camera the detector saw the frame through (`None` before the first frame).
    pub upright: Option<UprightView>,
    /// Every detection with all of its factors, in detector order.
    pub detections: Vec<FusedDetection>,
}

/// A pipeline with every stage boxed, for stages chosen at run time.
pub type BoxedPipeline = Pipeline<
    Box<dyn Orientation + Send>,
    Box<dyn Detector + Send>,
    Box<dyn ScaleFilter + Send>,
    Box<dyn SemanticMap + Send>,
    Box<dyn Fuser + Send>,
    Box<dyn ObjectStage + Send>,
>;

/// Runs orientation → detector → scale filter → semantic map → fuser → object stage on one
/// frame at a time.
///
/// Every stage is a type parameter, so a pipeline of concrete stages is monomorphised and
/// inlined, while [`Pipeline::boxed`] gives a [`BoxedPipeline`] whose stages are chosen at run
/// time. `()` is the no-op for every stage. The pipeline owns its scratch buffers: after the
/// first frames it allocates nothing per frame beyond what the stages themselves do.
///
/// ```
/// use ardet_core::{ArFrame, DetectContext, Detection, Detector, Gravity, Intrinsics, Pipeline, BBox, Category};
/// use nalgebra::Isometry3;
///
/// /// A detector that always sees one chair.
/// struct OneChair;
/// impl Detector for OneChair {
///     fn detect(&mut self, _: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> ardet_core::Result<()> {
///         out.push(Detection { bbox: BBox::new(10.0, 10.0, 50.0, 90.0)?, label: Category::from_name("chair")?, p_l: 0.8 });
///         Ok(())
///     }
/// }
///
/// let mut pipeline = Pipeline::new().with_detector(OneChair);
/// let frame = ArFrame::new(Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?, Isometry3::identity(), Gravity::arcore_world());
/// let output = pipeline.run(&frame)?;
/// assert_eq!(output.detections.len(), 1);
/// assert_eq!(output.detections[0].p, 0.8); // every other stage is the no-op `()`
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Pipeline<O = (), D = (), S = (), M = (), F = (), B = ()> {
    /// Stage 1: orientation correction.
    pub orientation: O,
    /// Stage 2: the 2D detector.
    pub detector: D,
    /// Stage 3: scale-based filtering.
    pub scale_filter: S,
    /// Stage 4: the online semantic map.
    pub map: M,
    /// Stage 5: score fusion.
    pub fuser: F,
    /// Stage 6 (optional, `()` = off): persistent 3D objects.
    pub objects: B,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    detections: Vec<Detection>,
    assessments: Vec<ScaleAssessment>,
    observations: Vec<crate::stage::MapObservation>,
    p_map: Vec<f64>,
}

impl Pipeline {
    /// A pipeline whose every stage is the no-op `()`; replace stages with the `with_*` methods.
    pub fn new() -> Self {
        Self::default()
    }
}

impl<O, D, S, M, F> Pipeline<O, D, S, M, F> {
    /// A pipeline of the given stages, without an object stage (`()`); add one with
    /// [`Pipeline::with_objects`].
    pub fn from_stages(orientation: O, detector: D, scale_filter: S, map: M, fuser: F) -> Self {
        Pipeline {
            orientation,
            detector,
            scale_filter,
            map,
            fuser,
            objects: (),
            scratch: Scratch::default(),
        }
    }
}

impl<O, D, S, M, F, B> Pipeline<O, D, S, M, F, B> {
    fn rebuild<O2, D2, S2, M2, F2, B2>(
        orientation: O2,
        detector: D2,
        scale_filter: S2,
        map: M2,
        fuser: F2,
        objects: B2,
        scratch: Scratch,
    ) -> Pipeline<O2, D2, S2, M2, F2, B2> {
        Pipeline {
            orientation,
            detector,
            scale_filter,
            map,
            fuser,
            objects,
            scratch,
        }
    }

    /// Replaces the orientation stage.
    pub fn with_orientation<O2>(self, orientation: O2) -> Pipeline<O2, D, S, M, F, B> {
        Self::rebuild(
            orientation,
            self.detector,
            self.scale_filter,
            self.map,
            self.fuser,
            self.objects,
            self.scratch,
        )
    }

    /// Replaces the detector.
    pub fn with_detector<D2>(self, detector: D2) -> Pipeline<O, D2, S, M, F, B> {
        Self::rebuild(
            self.orientation,
            detector,
            self.scale_filter,
            self.map,
            self.fuser,
            self.objects,
            self.scratch,
        )
    }

    /// Replaces the scale filter.
    pub fn with_scale_filter<S2>(self, scale_filter: S2) -> Pipeline<O, D, S2, M, F, B> {
        Self::rebuild(
            self.orientation,
            self.detector,
            scale_filter,
            self.map,
            self.fuser,
            self.objects,
            self.scratch,
        )
    }

    /// Replaces the semantic map.
    pub fn with_map<M2>(self, map: M2) -> Pipeline<O, D, S, M2, F, B> {
        Self::rebuild(
            self.orientation,
            self.detector,
            self.scale_filter,
            map,
            self.fuser,
            self.objects,
            self.scratch,
        )
    }

    /// Replaces the fuser.
    pub fn with_fuser<F2>(self, fuser: F2) -> Pipeline<O, D, S, M, F2, B> {
        Self::rebuild(
            self.orientation,
            self.detector,
            self.scale_filter,
            self.map,
            fuser,
            self.objects,
            self.scratch,
        )
    }

    /// Replaces the object stage (`()`, the default, is off).
    pub fn with_objects<B2>(self, objects: B2) -> Pipeline<O, D, S, M, F, B2> {
        Self::rebuild(
            self.orientation,
            self.detector,
            self.scale_filter,
            self.map,
            self.fuser,
            objects,
            self.scratch,
        )
    }

    /// The same stages, boxed behind trait objects.
    pub fn boxed(self) -> BoxedPipeline
    where
        O: Orientation + Send + 'static,
        D: Detector + Send + 'static,
        S: ScaleFilter + Send + 'static,
        M: SemanticMap + Send + 'static,
        F: Fuser + Send + 'static,
        B: ObjectStage + Send + 'static,
    {
        Self::rebuild(
            Box::new(self.orientation),
            Box::new(self.detector),
            Box::new(self.scale_filter),
            Box::new(self.map),
            Box::new(self.fuser),
            Box::new(self.objects),
            self.scratch,
        )
    }
}

impl<O, D, S, M, F, B> Pipeline<O, D, S, M, F, B>
where
    O: Orientation,
    D: Detector,
    S: ScaleFilter,
    M: SemanticMap,
    F: Fuser,
    B: ObjectStage,
{
    /// Runs one frame and returns a fresh output (allocates; see [`Pipeline::run_into`]).
    pub fn run(&mut self, frame: &ArFrame<'_>) -> Result<FrameOutput> {
        let mut output = FrameOutput::default();
        self.run_into(frame, &mut output)?;
        Ok(output)
    }

    /// Runs one frame into `output`, reusing its allocation.
    ///
    /// The frame is validated first; a stage that breaks its call protocol (a detection with a
    /// non-finite box or `p_l ∉ [0, 1]`, a wrong number of assessments or map scores, an
    /// object stage that leaves `p ∉ [0, 1]`) is an
    /// [`Error::Stage`] naming the stage, never a panic.
    pub fn run_into(&mut self, frame: &ArFrame<'_>, output: &mut FrameOutput) -> Result<()> {
        frame.validate()?;
        output.detections.clear();
        output.upright = None;
        let scratch = &mut self.scratch;

        let upright = self.orientation.upright(frame)?;
        output.upright = Some(upright);

        scratch.detections.clear();
        self.detector.detect(
            &DetectContext::new(frame, &upright),
            &mut scratch.detections,
        )?;
        // The field name is only formatted for an invalid detection: no allocation per frame.
        if let Some(i) = scratch.detections.iter().position(|d| !d.is_valid())
            && let Err(e) = scratch.detections[i].validate(&format!("detections[{i}]"))
        {
            return Err(Error::stage(StageKind::Detector, e));
        }

        scratch.assessments.clear();
        self.scale_filter.assess(
            &ScaleContext::new(frame, &upright),
            &scratch.detections,
            &mut scratch.assessments,
        )?;
        expect_count(
            StageKind::ScaleFilter,
            scratch.detections.len(),
            scratch.assessments.len(),
        )?;

        scratch.observations.clear();
        scratch
            .observations
            .extend(
                scratch
                    .detections
                    .iter()
                    .zip(&scratch.assessments)
                    .map(|(d, a)| MapObservation {
                        label: d.label,
                        p_l: d.p_l,
                        geometry: a.geometry,
                    }),
            );
        scratch.p_map.clear();
        let map_ctx = MapContext::new(frame.index, frame.camera_center());
        self.map
            .observe(&map_ctx, &scratch.observations, &mut scratch.p_map)?;
        expect_count(
            StageKind::SemanticMap,
            scratch.detections.len(),
            scratch.p_map.len(),
        )?;

        output.detections.extend(
            scratch
                .detections
                .iter()
                .zip(&scratch.assessments)
                .zip(&scratch.p_map)
                .map(|((d, a), &p_map)| {
                    let factors = Factors::new(d.p_l, a.p_scale, p_map);
                    FusedDetection {
                        bbox: d.bbox,
                        label: d.label,
                        p: self.fuser.fuse(d, &factors),
                        p_l: d.p_l,
                        p_scale: a.p_scale,
                        p_map,
                        geometry: a.geometry,
                        object: None,
                    }
                }),
        );
        self.objects
            .associate(&ObjectContext::new(frame, &upright), &mut output.detections)?;
        if let Some(i) = output
            .detections
            .iter()
            .position(|d| !(0.0..=1.0).contains(&d.p))
        {
            return Err(Error::stage(
                StageKind::Objects,
                format!(
                    "detections[{i}].p = {} is not in [0, 1]",
                    output.detections[i].p
                ),
            ));
        }
        Ok(())
    }
}

fn expect_count(stage: StageKind, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::stage(
            stage,
            format!("returned {got} results for {expected} detections"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BBox, Category, Gravity, Intrinsics};
    use nalgebra::Isometry3;

    struct Fixed(Vec<Detection>);
    impl Detector for Fixed {
        fn detect(&mut self, _: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()> {
            out.extend_from_slice(&self.0);
            Ok(())
        }
    }

    struct Halve;
    impl ScaleFilter for Halve {
        fn assess(
            &mut self,
            _: &ScaleContext<'_, '_>,
            d: &[Detection],
            out: &mut Vec<ScaleAssessment>,
        ) -> Result<()> {
            out.extend(d.iter().map(|_| ScaleAssessment {
                p_scale: 0.5,
                geometry: None,
            }));
            Ok(())
        }
    }

    struct Product;
    impl Fuser for Product {
        fn fuse(&self, _: &Detection, f: &Factors) -> f64 {
            f.p_l * f.p_scale * f.p_map
        }
    }

    struct Forgetful;
    impl SemanticMap for Forgetful {
        fn observe(
            &mut self,
            _: &MapContext,
            _: &[MapObservation],
            _: &mut Vec<f64>,
        ) -> Result<()> {
            Ok(())
        }
    }

    fn frame() -> ArFrame<'static> {
        ArFrame::new(
            Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap(),
            Isometry3::identity(),
            Gravity::arcore_world(),
        )
    }

    fn chair(p_l: f64) -> Detection {
        Detection {
            bbox: BBox::new(0.0, 0.0, 10.0, 10.0).unwrap(),
            label: Category::from_name("chair").unwrap(),
            p_l,
        }
    }

    #[test]
    fn generic_and_boxed_pipelines_agree() {
        let mut generic = Pipeline::new()
            .with_detector(Fixed(vec![chair(0.8), chair(0.4)]))
            .with_scale_filter(Halve)
            .with_fuser(Product);
        let mut boxed = Pipeline::new()
            .with_detector(Fixed(vec![chair(0.8), chair(0.4)]))
            .with_scale_filter(Halve)
            .with_fuser(Product)
            .boxed();
        let a = generic.run(&frame()).unwrap();
        let b = boxed.run(&frame()).unwrap();
        assert_eq!(a.detections, b.detections);
        assert_eq!(
            a.detections.iter().map(|d| d.p).collect::<Vec<_>>(),
            vec![0.4, 0.2]
        );
        assert_eq!(a.detections[0].p_map, 1.0);
    }

    #[test]
    fn bad_detector_output_is_a_stage_error() {
        let mut p = Pipeline::new().with_detector(Fixed(vec![chair(1.5)]));
        let err = p.run(&frame()).unwrap_err();
        assert!(
            matches!(
                err,
                Error::Stage {
                    stage: StageKind::Detector,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("detections[0].p_l"), "{err}");
    }

    #[test]
    fn a_map_that_forgets_to_score_is_a_stage_error() {
        let mut p = Pipeline::new()
            .with_detector(Fixed(vec![chair(0.5)]))
            .with_map(Forgetful);
        assert!(matches!(
            p.run(&frame()),
            Err(Error::Stage {
                stage: StageKind::SemanticMap,
                ..
            })
        ));
    }

    #[test]
    fn invalid_frame_is_rejected_before_any_stage_runs() {
        let mut bad = frame();
        bad.intrinsics.fx = 0.0;
        let mut p = Pipeline::new().with_detector(Fixed(vec![chair(0.5)]));
        assert!(matches!(p.run(&bad), Err(Error::NotPositive { .. })));
    }
}
