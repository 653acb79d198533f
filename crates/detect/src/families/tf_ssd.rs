//! TensorFlow Object Detection API SSD exports (`--layout tf-ssd`, `ssd`), e.g. the paper's
//! SSD MobileNet v1.
//!
//! Outputs `detection_boxes [1, N, 4]` (normalised `ymin, xmin, ymax, xmax`),
//! `detection_classes [1, N]` (1-based COCO ids as floats), `detection_scores [1, N]` and
//! optionally `num_detections [1]`, recognised by these names (any prefix, optional `:0`);
//! NMS already ran inside the graph. Input: NHWC uint8, RGB, raw 0–255, stretched (the graph
//! normalises itself). Post-processing: score > 0.3, no NMS, top 10.

use ardet_core::Category;
use ardet_orient::TensorSpec;

use crate::decode::{Candidate, TensorView, shape_error};
use crate::error::{Error, Result};
use crate::family::{BoundOutputs, DetectorFamily, OutputLayout, Recognition};
use crate::input::{ElementType, InputSpec, Resize};
use crate::nms::{PAPER_TOP_K, Postprocess};

/// The family (registered in [`crate::FAMILIES`]).
#[derive(Debug)]
pub(crate) struct TfSsd;

impl OutputLayout {
    /// TensorFlow Object Detection API SSD export (the paper's SSD MobileNet v1): outputs
    /// `detection_boxes [1, N, 4]` (normalised `ymin, xmin, ymax, xmax`), `detection_classes
    /// [1, N]` (1-based COCO ids as floats), `detection_scores [1, N]` and optionally
    /// `num_detections [1]`; NMS already ran inside the graph.
    #[allow(non_upper_case_globals)] // Was an enum variant: callers keep writing it so.
    pub const TfSsd: OutputLayout = OutputLayout::new(&TfSsd);
}

/// The SSD output names, without the `:0` suffix tf2onnx adds.
const SSD_NAMES: [&str; 4] = [
    "detection_boxes",
    "detection_classes",
    "detection_scores",
    "num_detections",
];

fn ssd_role(name: &str) -> Option<usize> {
    let base = name.strip_suffix(":0").unwrap_or(name);
    SSD_NAMES.iter().position(|n| base.ends_with(n))
}

impl DetectorFamily for TfSsd {
    fn name(&self) -> &'static str {
        "tf-ssd"
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["ssd"]
    }

    /// `[boxes, classes, scores]` or `[boxes, classes, scores, num_detections]`, by name.
    fn bind(
        &self,
        outputs: &[TensorView<'_>],
        _input_size: (u32, u32),
    ) -> std::result::Result<Vec<usize>, String> {
        let mut idx = Vec::with_capacity(4);
        for (role, name) in SSD_NAMES.iter().enumerate() {
            match outputs.iter().position(|t| ssd_role(t.name) == Some(role)) {
                Some(i) => idx.push(i),
                None if role == 3 => {}
                None => return Err(format!("tf-ssd needs an output {name}")),
            }
        }
        Ok(idx)
    }

    /// By name: outputs named `detection_boxes`, `detection_classes` and `detection_scores`.
    fn recognise(&self, outputs: &[TensorView<'_>], input_size: (u32, u32)) -> Recognition {
        if SSD_NAMES[..3]
            .iter()
            .enumerate()
            .all(|(role, _)| outputs.iter().any(|t| ssd_role(t.name) == Some(role)))
        {
            match self.bind(outputs, input_size) {
                Ok(indices) => Recognition::ByName(indices),
                Err(reason) => Recognition::No(reason),
            }
        } else {
            Recognition::No(
                "no outputs named detection_boxes/detection_classes/detection_scores".into(),
            )
        }
    }

    fn input_spec(&self, width: u32, height: u32) -> InputSpec {
        InputSpec::tf_ssd(width, height)
    }

    fn decode(
        &self,
        outputs: &BoundOutputs<'_, '_>,
        input_size: (u32, u32),
        score_threshold: f32,
        out: &mut Vec<Candidate>,
    ) -> Result<()> {
        let num = if outputs.len() > 3 {
            Some(outputs.get(3)?)
        } else {
            None
        };
        decode_tf_ssd(
            &SsdOutputs {
                boxes: outputs.get(0)?,
                classes: outputs.get(1)?,
                scores: outputs.get(2)?,
                num_detections: num,
            },
            input_size,
            score_threshold,
            out,
        )
    }

    fn postprocess(&self) -> Postprocess {
        Postprocess {
            score_threshold: 0.3,
            nms: None,
            top_k: PAPER_TOP_K,
        }
    }
}

impl InputSpec {
    /// TF-OD-API SSD: NHWC uint8, RGB, raw 0–255, stretched (the graph normalises itself).
    pub fn tf_ssd(width: u32, height: u32) -> Self {
        InputSpec {
            tensor: TensorSpec {
                layout: ardet_orient::Layout::Nhwc,
                ..TensorSpec::raw(width, height)
            },
            resize: Resize::Stretch,
            element: ElementType::U8,
        }
    }
}

/// The outputs of a TF Object Detection API SSD export.
#[derive(Debug, Clone, Copy)]
pub struct SsdOutputs<'a> {
    /// `detection_boxes [1, N, 4]`: normalised `ymin, xmin, ymax, xmax`.
    pub boxes: &'a TensorView<'a>,
    /// `detection_classes [1, N]`: 1-based COCO ids, as floats.
    pub classes: &'a TensorView<'a>,
    /// `detection_scores [1, N]`.
    pub scores: &'a TensorView<'a>,
    /// `num_detections [1]`: how many of the `N` rows are valid (all when absent).
    pub num_detections: Option<&'a TensorView<'a>>,
}

/// TF Object Detection API SSD: boxes scaled from normalised to input pixels; class ids that
/// are COCO ids outside the 80 detection categories (the 10 unused ids of the 90-id label
/// map) are skipped, a non-integer or non-positive class id is an error.
pub fn decode_tf_ssd(
    outputs: &SsdOutputs<'_>,
    input_size: (u32, u32),
    score_threshold: f32,
    out: &mut Vec<Candidate>,
) -> Result<()> {
    let SsdOutputs {
        boxes,
        classes,
        scores,
        num_detections,
    } = *outputs;
    let [1, n, 4] = *boxes.shape else {
        return Err(shape_error(boxes, "[1, N, 4]"));
    };
    for t in [classes, scores] {
        if t.shape != [1, n] {
            return Err(shape_error(t, format!("[1, {n}]")));
        }
    }
    let valid = match num_detections {
        Some(t) => {
            if t.data.len() != 1 {
                return Err(shape_error(t, "[1]"));
            }
            let v = t.value(0)?;
            if v < 0.0 || v.fract() != 0.0 {
                return Err(shape_error(t, "a non-negative whole count"));
            }
            (v as usize).min(n)
        }
        None => n,
    };
    let (w, h) = (input_size.0 as f32, input_size.1 as f32);
    for i in 0..valid {
        let score = scores.value(i)?;
        if score <= score_threshold {
            continue;
        }
        let id = classes.value(i)?;
        if id < 1.0 || (id - id.round()).abs() > 1e-3 || id > u32::MAX as f32 {
            return Err(Error::OutputShape {
                output: classes.name.into(),
                expected: format!("1-based COCO ids (row {i} holds {id})"),
                shape: classes.shape.to_vec(),
            });
        }
        let Some(label) = Category::from_coco_id(id.round() as u32) else {
            continue;
        };
        let ymin = boxes.value(4 * i)?;
        let xmin = boxes.value(4 * i + 1)?;
        let ymax = boxes.value(4 * i + 2)?;
        let xmax = boxes.value(4 * i + 3)?;
        out.push(Candidate {
            x0: xmin.min(xmax) * w,
            y0: ymin.min(ymax) * h,
            x1: xmin.max(xmax) * w,
            y1: ymin.max(ymax) * h,
            label,
            score: score.min(1.0),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chair() -> Category {
        Category::from_name("chair").unwrap()
    }

    #[test]
    fn ssd_decode_by_hand() {
        let boxes = [0.1f32, 0.2, 0.5, 0.6, 0.6, 0.6, 0.5, 0.5];
        let classes = [62.0f32, 1.0];
        let scores = [0.9f32, 0.7];
        let (bs, cs) = ([1, 2, 4], [1, 2]);
        let b = TensorView::new("detection_boxes", &bs, &boxes).unwrap();
        let c = TensorView::new("detection_classes", &cs, &classes).unwrap();
        let s = TensorView::new("detection_scores", &cs, &scores).unwrap();
        let mut out = Vec::new();
        let outputs = SsdOutputs {
            boxes: &b,
            classes: &c,
            scores: &s,
            num_detections: None,
        };
        decode_tf_ssd(&outputs, (100, 200), 0.5, &mut out).unwrap();
        assert_eq!(out.len(), 2);
        // COCO id 62 is chair; boxes scale by (W, H) = (100, 200).
        assert_eq!(out[0].label, chair());
        assert!((out[0].x0 - 20.0).abs() < 1e-4 && (out[0].y0 - 20.0).abs() < 1e-4);
        assert!((out[0].x1 - 60.0).abs() < 1e-4 && (out[0].y1 - 100.0).abs() < 1e-4);
        // Swapped corners are put in order.
        assert!((out[1].x0 - 50.0).abs() < 1e-4 && (out[1].y1 - 120.0).abs() < 1e-4);
        assert_eq!(out[1].label, Category::from_name("person").unwrap());

        // A fractional class id is an error naming the output.
        let bad = [62.5f32, 1.0];
        let c = TensorView::new("detection_classes", &cs, &bad).unwrap();
        let outputs = SsdOutputs {
            boxes: &b,
            classes: &c,
            scores: &s,
            num_detections: None,
        };
        let err = decode_tf_ssd(&outputs, (100, 200), 0.5, &mut out).unwrap_err();
        assert!(err.to_string().contains("detection_classes"), "{err}");
    }
}
