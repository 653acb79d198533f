//! Ultralytics YOLOv8 / YOLO11 exports (`--layout ultralytics`, `yolov8`, `yolo11`).
//!
//! One output `[1, 4 + 80, N]`, channel-major; rows 0–3 are `cx, cy, w, h` in input pixels,
//! rows 4–83 sigmoided class probabilities, no objectness. Score = best class probability.
//! Input: NCHW float32, RGB, /255, centred letterbox with rounded content size, padded with
//! 114. Post-processing: score > 0.25, class-aware NMS at IoU 0.7, top 10.

use ardet_orient::{LetterboxRounding, Placement, TensorSpec};

use crate::decode::{COCO_CLASSES, Candidate, TensorView, label_from_index, shape_error};
use crate::error::Result;
use crate::family::{BoundOutputs, DetectorFamily, OutputLayout};
use crate::input::{ElementType, InputSpec, Resize};
use crate::nms::{Nms, PAPER_TOP_K, Postprocess};

/// The family (registered in [`crate::FAMILIES`]).
#[derive(Debug)]
pub(crate) struct Ultralytics;

impl OutputLayout {
    /// Ultralytics YOLOv8 / YOLO11 export: one output `[1, 4 + 80, N]`, channel-major; rows 0–3
    /// are `cx, cy, w, h` in input pixels, rows 4–83 sigmoided class probabilities, no
    /// objectness. Score = best class probability.
    #[allow(non_upper_case_globals)] // Was an enum variant: callers keep writing it so.
    pub const Ultralytics: OutputLayout = OutputLayout::new(&Ultralytics);
}

impl DetectorFamily for Ultralytics {
    fn name(&self) -> &'static str {
        "ultralytics"
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["yolov8", "yolo11"]
    }

    /// The first output shaped `[1, 84, N]`.
    fn bind(
        &self,
        outputs: &[TensorView<'_>],
        _input_size: (u32, u32),
    ) -> std::result::Result<Vec<usize>, String> {
        outputs
            .iter()
            .position(|t| t.shape.len() == 3 && t.shape[0] == 1 && t.shape[1] == 4 + COCO_CLASSES)
            .map(|i| vec![i])
            .ok_or_else(|| format!("ultralytics needs an output [1, {}, N]", 4 + COCO_CLASSES))
    }

    fn input_spec(&self, width: u32, height: u32) -> InputSpec {
        InputSpec::ultralytics(width, height)
    }

    fn decode(
        &self,
        outputs: &BoundOutputs<'_, '_>,
        _input_size: (u32, u32),
        score_threshold: f32,
        out: &mut Vec<Candidate>,
    ) -> Result<()> {
        decode_ultralytics(outputs.get(0)?, score_threshold, out)
    }

    fn postprocess(&self) -> Postprocess {
        Postprocess {
            score_threshold: 0.25,
            nms: Some(Nms {
                iou_threshold: 0.7,
                class_agnostic: false,
            }),
            top_k: PAPER_TOP_K,
        }
    }
}

impl InputSpec {
    /// Ultralytics YOLOv8/YOLO11: NCHW float32, RGB, /255, centred letterbox with rounded
    /// content size, padded with 114.
    pub fn ultralytics(width: u32, height: u32) -> Self {
        InputSpec {
            tensor: TensorSpec {
                width,
                height,
                ..TensorSpec::ultralytics(width)
            },
            resize: Resize::Letterbox {
                placement: Placement::Centered,
                rounding: LetterboxRounding::Round,
            },
            element: ElementType::F32,
        }
    }
}

/// Ultralytics YOLOv8/YOLO11 `[1, 84, N]`: `cx, cy, w, h` rows, then 80 class-probability rows.
pub fn decode_ultralytics(
    output: &TensorView<'_>,
    score_threshold: f32,
    out: &mut Vec<Candidate>,
) -> Result<()> {
    let rows = 4 + COCO_CLASSES;
    let [1, r, n] = *output.shape else {
        return Err(shape_error(output, format!("[1, {rows}, N]")));
    };
    if r != rows || output.data.len() != rows * n {
        return Err(shape_error(output, format!("[1, {rows}, N]")));
    }
    for i in 0..n {
        let mut best = 0usize;
        let mut best_p = f32::NEG_INFINITY;
        for c in 0..COCO_CLASSES {
            let p = output.value((4 + c) * n + i)?;
            if p > best_p {
                best_p = p;
                best = c;
            }
        }
        if best_p > score_threshold {
            let cx = output.value(i)?;
            let cy = output.value(n + i)?;
            let w = output.value(2 * n + i)?;
            let h = output.value(3 * n + i)?;
            out.push(Candidate {
                x0: cx - 0.5 * w,
                y0: cy - 0.5 * h,
                x1: cx + 0.5 * w,
                y1: cy + 0.5 * h,
                label: label_from_index(output, best)?,
                score: best_p.min(1.0),
            });
        }
    }
    Ok(())
}

/// An Ultralytics `[1, 84, n]` tensor with the given anchors `(cx, cy, w, h, class, p)`.
#[cfg(test)]
pub(crate) fn ultralytics_data(anchors: &[(f32, f32, f32, f32, usize, f32)]) -> Vec<f32> {
    let n = anchors.len();
    let mut data = vec![0.0; 84 * n];
    for (i, &(cx, cy, w, h, c, p)) in anchors.iter().enumerate() {
        data[i] = cx;
        data[n + i] = cy;
        data[2 * n + i] = w;
        data[3 * n + i] = h;
        data[(4 + c) * n + i] = p;
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::Category;

    fn chair() -> Category {
        Category::from_name("chair").unwrap()
    }

    #[test]
    fn ultralytics_decodes_centre_size_and_best_class() {
        let data = ultralytics_data(&[
            (10.0, 20.0, 4.0, 6.0, 56, 0.9),
            (1.0, 1.0, 2.0, 2.0, 0, 0.25),
        ]);
        let shape = [1, 84, 2];
        let t = TensorView::new("output0", &shape, &data).unwrap();
        let mut out = Vec::new();
        decode_ultralytics(&t, 0.25, &mut out).unwrap();
        // The second anchor scores exactly the threshold: dropped (strictly greater keeps).
        assert_eq!(
            out,
            vec![Candidate {
                x0: 8.0,
                y0: 17.0,
                x1: 12.0,
                y1: 23.0,
                label: chair(),
                score: 0.9
            }]
        );
    }
}
