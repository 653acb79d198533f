//! Shared workloads for ardet's criterion benchmarks (the paper workload of spec §8), also
//! used by the tests that make claims about the same hot path (no allocation per frame).

pub mod workloads;

use ardet_core::{DetectContext, Detection, Detector, Error, StageKind};
use ardet_orient::{LetterboxRounding, Placement, TensorSpec, Warper};

/// Stands in for a DNN: does the real preprocessing (one fused warp of the original image into
/// the detector's input tensor, through the frame's upright view) and returns fixed boxes, so a
/// pipeline run measures everything but inference.
#[derive(Debug)]
pub struct PreprocessOnly {
    warper: Warper,
    spec: TensorSpec,
    tensor: Vec<f32>,
    /// The boxes returned on every frame (upright frame's pixels).
    pub boxes: Vec<Detection>,
}

impl PreprocessOnly {
    /// A raw (0–255, RGB, NCHW) `size x size` input, YOLOX-style top-left letterbox.
    pub fn new(size: u32, boxes: Vec<Detection>) -> Self {
        let spec = TensorSpec::raw(size, size);
        PreprocessOnly {
            warper: Warper::new(),
            tensor: vec![0.0; 3 * size as usize * size as usize],
            spec,
            boxes,
        }
    }
}

impl Detector for PreprocessOnly {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let image = ctx
            .frame
            .image
            .ok_or_else(|| Error::stage(StageKind::Detector, "no image"))?;
        self.warper
            .warp_upright_into_tensor(
                &image,
                ctx.upright,
                &self.spec,
                Placement::TopLeft,
                LetterboxRounding::Floor,
                &mut self.tensor,
            )
            .map_err(|e| Error::stage(StageKind::Detector, e))?;
        std::hint::black_box(&self.tensor);
        out.extend_from_slice(&self.boxes);
        Ok(())
    }
}
