//! YOLOX exports (`--layout yolox`).
//!
//! One output `[1, N, 5 + 80]` with `N = Σ_s (W/s)·(H/s)` grid cells over the strides 8, 16,
//! 32 (row-major within a level, x fastest); columns `tx, ty, tw, th, obj, cls0..cls79`, `obj`
//! and `cls` already sigmoided. Grid decode: `cx = (tx + gx)·s`, `cy = (ty + gy)·s`,
//! `w = exp(tw)·s`, `h = exp(th)·s`, score = `obj · cls_c` of the best class. Input: NCHW
//! float32, BGR, raw 0–255, top-left letterbox with floored content size, padded with 114.
//! Post-processing: score > 0.1, class-agnostic NMS at IoU 0.45, top 10.

use ardet_orient::{LetterboxRounding, Placement, TensorSpec};

use crate::decode::{COCO_CLASSES, Candidate, TensorView, label_from_index, shape_error};
use crate::error::{Error, Result};
use crate::family::{BoundOutputs, DetectorFamily, OutputLayout};
use crate::input::{ElementType, InputSpec, Resize};
use crate::nms::{Nms, PAPER_TOP_K, Postprocess};

/// YOLOX's default feature-map strides, in the order its output concatenates them.
pub const YOLOX_STRIDES: [u32; 3] = [8, 16, 32];

/// The family (registered in [`crate::FAMILIES`] with [`YOLOX_STRIDES`]).
#[derive(Debug)]
pub(crate) struct Yolox {
    /// Feature-map strides, in output order (YOLOX: 8, 16, 32).
    pub(crate) strides: [u32; 3],
}

impl Yolox {
    /// YOLOX with its default strides 8, 16, 32.
    pub(crate) const DEFAULT: Yolox = Yolox {
        strides: YOLOX_STRIDES,
    };
}

impl OutputLayout {
    /// YOLOX export with its default strides 8, 16, 32: one output `[1, N, 5 + 80]` with
    /// `N = Σ_s (W/s)·(H/s)` grid cells over the strides (row-major within a level, x
    /// fastest); columns `tx, ty, tw, th, obj, cls0..cls79`, `obj` and `cls` already
    /// sigmoided. Grid decode: `cx = (tx + gx)·s`, `cy = (ty + gy)·s`, `w = exp(tw)·s`,
    /// `h = exp(th)·s`, score = `obj · cls_c` of the best class.
    pub const YOLOX: OutputLayout = OutputLayout::new(&Yolox::DEFAULT);
}

impl DetectorFamily for Yolox {
    fn name(&self) -> &'static str {
        "yolox"
    }

    /// The first output shaped `[1, N, 85]` with `N` the grid-cell count for `input_size`.
    fn bind(
        &self,
        outputs: &[TensorView<'_>],
        input_size: (u32, u32),
    ) -> std::result::Result<Vec<usize>, String> {
        let strides = self.strides;
        let cells = yolox_cells(&strides, input_size).ok_or_else(|| {
            format!(
                "yolox strides {strides:?} do not divide the input size {}x{}",
                input_size.0, input_size.1
            )
        })?;
        outputs
            .iter()
            .position(|t| t.shape == [1, cells, 5 + COCO_CLASSES])
            .map(|i| vec![i])
            .ok_or_else(|| {
                format!(
                    "yolox needs an output [1, {cells}, {}] for a {}x{} input",
                    5 + COCO_CLASSES,
                    input_size.0,
                    input_size.1
                )
            })
    }

    fn input_spec(&self, width: u32, height: u32) -> InputSpec {
        InputSpec::yolox(width, height)
    }

    fn decode(
        &self,
        outputs: &BoundOutputs<'_, '_>,
        input_size: (u32, u32),
        score_threshold: f32,
        out: &mut Vec<Candidate>,
    ) -> Result<()> {
        decode_yolox(
            outputs.get(0)?,
            input_size,
            &self.strides,
            score_threshold,
            out,
        )
    }

    fn postprocess(&self) -> Postprocess {
        Postprocess {
            score_threshold: 0.1,
            nms: Some(Nms {
                iou_threshold: 0.45,
                class_agnostic: true,
            }),
            top_k: PAPER_TOP_K,
        }
    }
}

impl InputSpec {
    /// YOLOX: NCHW float32, BGR, raw 0–255, top-left letterbox with floored content size,
    /// padded with 114 (`shared/models/README.md`).
    pub fn yolox(width: u32, height: u32) -> Self {
        InputSpec {
            tensor: TensorSpec {
                width,
                height,
                ..TensorSpec::yolox(width)
            },
            resize: Resize::Letterbox {
                placement: Placement::TopLeft,
                rounding: LetterboxRounding::Floor,
            },
            element: ElementType::F32,
        }
    }
}

pub(crate) fn yolox_cells(strides: &[u32; 3], input_size: (u32, u32)) -> Option<usize> {
    let (w, h) = input_size;
    let mut cells = 0usize;
    for &s in strides {
        if s == 0 || w % s != 0 || h % s != 0 {
            return None;
        }
        // Checked: a hostile input size (2³² x 2³²) overflowed the sum (fuzz regression
        // `yolox-cells-add-overflow`).
        let level = ((w / s) as usize).checked_mul((h / s) as usize)?;
        cells = cells.checked_add(level)?;
    }
    Some(cells)
}

/// YOLOX `[1, N, 85]` with the grid decode of [`OutputLayout::YOLOX`] over `strides`.
pub fn decode_yolox(
    output: &TensorView<'_>,
    input_size: (u32, u32),
    strides: &[u32; 3],
    score_threshold: f32,
    out: &mut Vec<Candidate>,
) -> Result<()> {
    let cols = 5 + COCO_CLASSES;
    let cells = yolox_cells(strides, input_size).ok_or_else(|| {
        shape_error(
            output,
            format!(
                "strides {strides:?} dividing the {}x{} input",
                input_size.0, input_size.1
            ),
        )
    })?;
    if output.shape != [1, cells, cols] {
        return Err(shape_error(output, format!("[1, {cells}, {cols}]")));
    }
    let mut cell = 0usize;
    for &s in strides {
        let (gw, gh) = (input_size.0 / s, input_size.1 / s);
        let s = s as f32;
        for gy in 0..gh {
            for gx in 0..gw {
                let base = cell * cols;
                cell += 1;
                let obj = output.value(base + 4)?;
                let mut best = 0usize;
                let mut best_p = f32::NEG_INFINITY;
                for c in 0..COCO_CLASSES {
                    let p = output.value(base + 5 + c)?;
                    if p > best_p {
                        best_p = p;
                        best = c;
                    }
                }
                let score = obj * best_p;
                if score > score_threshold {
                    let cx = (output.value(base)? + gx as f32) * s;
                    let cy = (output.value(base + 1)? + gy as f32) * s;
                    let w = output.value(base + 2)?.exp() * s;
                    let h = output.value(base + 3)?.exp() * s;
                    if !(w.is_finite() && h.is_finite()) {
                        return Err(Error::NonFiniteOutput {
                            output: output.name.into(),
                            index: base + if w.is_finite() { 3 } else { 2 },
                            value: if w.is_finite() { h } else { w },
                        });
                    }
                    out.push(Candidate {
                        x0: cx - 0.5 * w,
                        y0: cy - 0.5 * h,
                        x1: cx + 0.5 * w,
                        y1: cy + 0.5 * h,
                        label: label_from_index(output, best)?,
                        score: score.min(1.0),
                    });
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::Category;

    #[test]
    fn yolox_grid_decode_by_hand() {
        // Stride 32 does not divide a 16x16 input.
        assert!(yolox_cells(&YOLOX_STRIDES, (16, 16)).is_none());
        // 32x32: 16 + 4 + 1 = 21 cells.
        assert_eq!(yolox_cells(&YOLOX_STRIDES, (32, 32)), Some(21));
        let mut data = vec![0.0f32; 21 * 85];
        // Cell 6 = stride 8, gx 2, gy 1: tx 0.25, ty 0.5, tw 0, th ln 2.
        let row = &mut data[6 * 85..7 * 85];
        row[..5].copy_from_slice(&[0.25, 0.5, 0.0, 2f32.ln(), 0.5]);
        row[5 + 62] = 0.8;
        row[5 + 3] = 0.4;
        let shape = [1, 21, 85];
        let t = TensorView::new("output", &shape, &data).unwrap();
        let mut out = Vec::new();
        decode_yolox(&t, (32, 32), &YOLOX_STRIDES, 0.1, &mut out).unwrap();
        assert_eq!(out.len(), 1);
        let c = out[0];
        // cx = (0.25 + 2)·8 = 18, cy = (0.5 + 1)·8 = 12, w = 8, h = 16, score 0.5·0.8.
        assert_eq!(c.label, Category::from_index(62).unwrap());
        assert_eq!(c.score, 0.5 * 0.8);
        assert_eq!((c.x0, c.x1), (14.0, 22.0));
        assert!(
            (c.y0 - 4.0).abs() < 1e-5 && (c.y1 - 20.0).abs() < 1e-5,
            "{c:?}"
        );
    }
}
