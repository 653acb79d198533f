//! Output decoders: raw model outputs → scored boxes in the model input tensor's pixels.
//!
//! Pure functions on slices, so they are tested without ONNX Runtime. Each decoder reads the
//! shapes of the tensors the model actually returned (some files declare wrong ones), checks
//! them, and rejects NaN or infinite values with an error naming the output and the index.

use ardet_core::Category;

use crate::error::{Error, Result};

/// Number of classes of a COCO-80 detector.
pub const COCO_CLASSES: usize = 80;

/// YOLOX's default feature-map strides, in the order its output concatenates them.
pub const YOLOX_STRIDES: [u32; 3] = [8, 16, 32];

/// One output tensor as the runtime returned it: name, actual shape, row-major data.
#[derive(Debug, Clone, Copy)]
pub struct TensorView<'a> {
    /// Output name, as the model declares it.
    pub name: &'a str,
    /// The actual shape of the returned tensor.
    pub shape: &'a [usize],
    /// Row-major values (`shape.iter().product()` of them).
    pub data: &'a [f32],
}

impl<'a> TensorView<'a> {
    /// A view; fails if `data` does not hold exactly `shape`'s element count.
    pub fn new(name: &'a str, shape: &'a [usize], data: &'a [f32]) -> Result<Self> {
        // Checked: a product that wraps (84 · 2⁶² = 0 in usize) must not match empty data.
        let count =
            ardet_core::limits::tensor_elements(name, shape).map_err(|e| Error::OutputShape {
                output: name.into(),
                expected: e.to_string(),
                shape: shape.to_vec(),
            })?;
        if count != data.len() {
            return Err(Error::OutputShape {
                output: name.into(),
                expected: format!("{count} values for the shape"),
                shape: shape.to_vec(),
            });
        }
        Ok(TensorView { name, shape, data })
    }

    fn value(&self, index: usize) -> Result<f32> {
        let v = self.data[index];
        if v.is_finite() {
            Ok(v)
        } else {
            Err(Error::NonFiniteOutput {
                output: self.name.into(),
                index,
                value: v,
            })
        }
    }
}

/// A scored box before non-maximum suppression, in the pixels of the model's input tensor
/// (`x0 ≤ x1`, `y0 ≤ y1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Left edge.
    pub x0: f32,
    /// Top edge.
    pub y0: f32,
    /// Right edge.
    pub x1: f32,
    /// Bottom edge.
    pub y1: f32,
    /// The class, mapped to its COCO category.
    pub label: Category,
    /// The detector's score `p_l`, in `[0, 1]`.
    pub score: f32,
}

impl Candidate {
    /// Area in square pixels (0 for an empty box).
    pub fn area(&self) -> f32 {
        (self.x1 - self.x0).max(0.0) * (self.y1 - self.y0).max(0.0)
    }

    /// Intersection over union with `other`; 0 when both are empty.
    pub fn iou(&self, other: &Candidate) -> f32 {
        let w = (self.x1.min(other.x1) - self.x0.max(other.x0)).max(0.0);
        let h = (self.y1.min(other.y1) - self.y0.max(other.y0)).max(0.0);
        let inter = w * h;
        let union = self.area() + other.area() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }
}

/// How a model's outputs are laid out, i.e. which decoder reads them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum OutputLayout {
    /// Ultralytics YOLOv8 / YOLO11 export: one output `[1, 4 + 80, N]`, channel-major; rows 0–3
    /// are `cx, cy, w, h` in input pixels, rows 4–83 sigmoided class probabilities, no
    /// objectness. Score = best class probability.
    Ultralytics,
    /// YOLOX export: one output `[1, N, 5 + 80]` with `N = Σ_s (W/s)·(H/s)` grid cells over
    /// `strides` (row-major within a level, x fastest); columns `tx, ty, tw, th, obj,
    /// cls0..cls79`, `obj` and `cls` already sigmoided. Grid decode: `cx = (tx + gx)·s`,
    /// `cy = (ty + gy)·s`, `w = exp(tw)·s`, `h = exp(th)·s`, score = `obj · cls_c` of the best
    /// class.
    Yolox {
        /// Feature-map strides, in output order (YOLOX: 8, 16, 32).
        strides: [u32; 3],
    },
    /// TensorFlow Object Detection API SSD export (the paper's SSD MobileNet v1): outputs
    /// `detection_boxes [1, N, 4]` (normalised `ymin, xmin, ymax, xmax`), `detection_classes
    /// [1, N]` (1-based COCO ids as floats), `detection_scores [1, N]` and optionally
    /// `num_detections [1]`; NMS already ran inside the graph.
    TfSsd,
}

impl OutputLayout {
    /// YOLOX with its default strides 8, 16, 32.
    pub const YOLOX: OutputLayout = OutputLayout::Yolox {
        strides: YOLOX_STRIDES,
    };

    /// A short name for messages and the CLI: `ultralytics`, `yolox`, `tf-ssd`.
    pub fn name(&self) -> &'static str {
        match self {
            OutputLayout::Ultralytics => "ultralytics",
            OutputLayout::Yolox { .. } => "yolox",
            OutputLayout::TfSsd => "tf-ssd",
        }
    }
}

impl std::str::FromStr for OutputLayout {
    type Err = Error;

    /// Parses [`OutputLayout::name`]'s names (`yolox` has the default strides).
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "ultralytics" | "yolov8" | "yolo11" => Ok(OutputLayout::Ultralytics),
            "yolox" => Ok(OutputLayout::YOLOX),
            "tf-ssd" | "ssd" => Ok(OutputLayout::TfSsd),
            other => Err(Error::InvalidConfig {
                field: "output layout".into(),
                reason: format!("unknown layout {other:?} (expected ultralytics, yolox or tf-ssd)"),
            }),
        }
    }
}

/// Which outputs feed the decoder: the layout and the output indices it reads (one for the
/// YOLO layouts; boxes, classes, scores and optionally the count for [`OutputLayout::TfSsd`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecoderBinding {
    /// The decoder.
    pub layout: OutputLayout,
    /// YOLO layouts: `[output]`; SSD: `[boxes, classes, scores]` or `[…, num_detections]`.
    pub outputs: Vec<usize>,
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

/// `name [d0, d1, …]` for every output, `; `-separated.
pub fn describe_outputs(outputs: &[TensorView<'_>]) -> String {
    outputs
        .iter()
        .map(|t| format!("{} {:?}", t.name, t.shape))
        .collect::<Vec<_>>()
        .join("; ")
}

fn yolox_cells(strides: &[u32; 3], input_size: (u32, u32)) -> Option<usize> {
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

impl DecoderBinding {
    /// Chooses the decoder from the outputs' names and actual shapes.
    ///
    /// Rules, first match wins: outputs named `detection_boxes`, `detection_classes` and
    /// `detection_scores` (any prefix, optional `:0`) → [`OutputLayout::TfSsd`]; then the first
    /// output shaped `[1, 84, N]` → [`OutputLayout::Ultralytics`]; then the first shaped
    /// `[1, N, 85]` with `N` the YOLOX grid-cell count for `input_size` (width, height) →
    /// [`OutputLayout::Yolox`]. Anything else is [`Error::UnsupportedOutputs`], naming every
    /// output and shape.
    pub fn select(outputs: &[TensorView<'_>], input_size: (u32, u32)) -> Result<Self> {
        if SSD_NAMES[..3]
            .iter()
            .enumerate()
            .all(|(role, _)| outputs.iter().any(|t| ssd_role(t.name) == Some(role)))
        {
            return Self::bind(OutputLayout::TfSsd, outputs, input_size);
        }
        let mut reasons = Vec::new();
        for layout in [OutputLayout::Ultralytics, OutputLayout::YOLOX] {
            match Self::bind(layout, outputs, input_size) {
                Ok(binding) => return Ok(binding),
                Err(Error::UnsupportedOutputs { reason, .. }) => reasons.push(reason),
                Err(e) => return Err(e),
            }
        }
        reasons.push("no outputs named detection_boxes/detection_classes/detection_scores".into());
        Err(Error::UnsupportedOutputs {
            outputs: describe_outputs(outputs),
            reason: reasons.join("; "),
        })
    }

    /// Binds an explicitly chosen layout (an override) to the outputs, checking the shapes.
    pub fn bind(
        layout: OutputLayout,
        outputs: &[TensorView<'_>],
        input_size: (u32, u32),
    ) -> Result<Self> {
        let unsupported = |reason: String| Error::UnsupportedOutputs {
            outputs: describe_outputs(outputs),
            reason,
        };
        match layout {
            OutputLayout::Ultralytics => outputs
                .iter()
                .position(|t| {
                    t.shape.len() == 3 && t.shape[0] == 1 && t.shape[1] == 4 + COCO_CLASSES
                })
                .map(|i| DecoderBinding {
                    layout,
                    outputs: vec![i],
                })
                .ok_or_else(|| {
                    unsupported(format!(
                        "ultralytics needs an output [1, {}, N]",
                        4 + COCO_CLASSES
                    ))
                }),
            OutputLayout::Yolox { strides } => {
                let cells = yolox_cells(&strides, input_size).ok_or_else(|| {
                    unsupported(format!(
                        "yolox strides {strides:?} do not divide the input size {}x{}",
                        input_size.0, input_size.1
                    ))
                })?;
                outputs
                    .iter()
                    .position(|t| t.shape == [1, cells, 5 + COCO_CLASSES])
                    .map(|i| DecoderBinding {
                        layout,
                        outputs: vec![i],
                    })
                    .ok_or_else(|| {
                        unsupported(format!(
                            "yolox needs an output [1, {cells}, {}] for a {}x{} input",
                            5 + COCO_CLASSES,
                            input_size.0,
                            input_size.1
                        ))
                    })
            }
            OutputLayout::TfSsd => {
                let mut idx = Vec::with_capacity(4);
                for (role, name) in SSD_NAMES.iter().enumerate() {
                    match outputs.iter().position(|t| ssd_role(t.name) == Some(role)) {
                        Some(i) => idx.push(i),
                        None if role == 3 => {}
                        None => return Err(unsupported(format!("tf-ssd needs an output {name}"))),
                    }
                }
                Ok(DecoderBinding {
                    layout,
                    outputs: idx,
                })
            }
        }
    }

    /// Decodes every candidate with score `> score_threshold` into `out` (appended), in input
    /// tensor pixels. `input_size` is the tensor's (width, height).
    pub fn decode(
        &self,
        outputs: &[TensorView<'_>],
        input_size: (u32, u32),
        score_threshold: f32,
        out: &mut Vec<Candidate>,
    ) -> Result<()> {
        let get = |k: usize| -> Result<&TensorView<'_>> {
            self.outputs
                .get(k)
                .and_then(|&i| outputs.get(i))
                .ok_or_else(|| Error::UnsupportedOutputs {
                    outputs: describe_outputs(outputs),
                    reason: format!("{} decoder bound to a missing output", self.layout.name()),
                })
        };
        match self.layout {
            OutputLayout::Ultralytics => decode_ultralytics(get(0)?, score_threshold, out),
            OutputLayout::Yolox { strides } => {
                decode_yolox(get(0)?, input_size, &strides, score_threshold, out)
            }
            OutputLayout::TfSsd => {
                let num = if self.outputs.len() > 3 {
                    Some(get(3)?)
                } else {
                    None
                };
                decode_tf_ssd(
                    &SsdOutputs {
                        boxes: get(0)?,
                        classes: get(1)?,
                        scores: get(2)?,
                        num_detections: num,
                    },
                    input_size,
                    score_threshold,
                    out,
                )
            }
        }
    }
}

fn shape_error(t: &TensorView<'_>, expected: impl Into<String>) -> Error {
    Error::OutputShape {
        output: t.name.into(),
        expected: expected.into(),
        shape: t.shape.to_vec(),
    }
}

fn label_from_index(t: &TensorView<'_>, class: usize) -> Result<Category> {
    // `class < COCO_CLASSES` is guaranteed by the shape checks; keep the error anyway.
    Category::from_index(class).ok_or_else(|| shape_error(t, "80 COCO classes"))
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

/// YOLOX `[1, N, 85]` with the grid decode of [`OutputLayout::Yolox`].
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

    /// Issue 16: `84 · 2⁶²` wraps to 0 in usize, so the view accepted empty data and the
    /// Ultralytics decoder then indexed past it (a panic). The count is checked now.
    #[test]
    fn a_tensor_view_of_shape_1_84_2pow62_without_data_is_refused() {
        let shape = [1, 84, 1usize << 62];
        let err = TensorView::new("output0", &shape, &[]).unwrap_err();
        assert!(matches!(err, Error::OutputShape { .. }), "{err}");
        assert!(err.to_string().contains("MAX_TENSOR_ELEMENTS"), "{err}");
        // And a product that overflows outright.
        assert!(TensorView::new("t", &[usize::MAX, 2], &[]).is_err());
    }

    fn chair() -> Category {
        Category::from_name("chair").unwrap()
    }

    /// An Ultralytics `[1, 84, n]` tensor with the given anchors `(cx, cy, w, h, class, p)`.
    fn ultralytics_data(anchors: &[(f32, f32, f32, f32, usize, f32)]) -> Vec<f32> {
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

    #[test]
    fn non_finite_values_are_errors_naming_the_output_and_index() {
        let mut data = ultralytics_data(&[(10.0, 20.0, 4.0, 6.0, 56, 0.9)]);
        data[4 + 56] = f32::NAN;
        let shape = [1, 84, 1];
        let t = TensorView::new("output0", &shape, &data).unwrap();
        let err = decode_ultralytics(&t, 0.25, &mut Vec::new()).unwrap_err();
        assert!(
            matches!(err, Error::NonFiniteOutput { ref output, index: 60, .. } if output == "output0"),
            "{err}"
        );
        // exp overflow of a YOLOX size term.
        let mut data = vec![0.0f32; 21 * 85];
        data[..5].copy_from_slice(&[0.0, 0.0, 200.0, 0.0, 1.0]);
        data[5] = 1.0;
        let shape = [1, 21, 85];
        let t = TensorView::new("output", &shape, &data).unwrap();
        let err = decode_yolox(&t, (32, 32), &YOLOX_STRIDES, 0.1, &mut Vec::new()).unwrap_err();
        assert!(
            matches!(err, Error::NonFiniteOutput { index: 2, .. }),
            "{err}"
        );
    }

    #[test]
    fn views_check_their_length_and_decoders_their_shapes() {
        assert!(matches!(
            TensorView::new("x", &[1, 84, 2], &[0.0; 3]),
            Err(Error::OutputShape { .. })
        ));
        let data = vec![0.0; 85 * 3];
        let shape = [1, 85, 3];
        let t = TensorView::new("output0", &shape, &data).unwrap();
        assert!(matches!(
            decode_ultralytics(&t, 0.1, &mut Vec::new()),
            Err(Error::OutputShape { .. })
        ));
    }

    #[test]
    fn selection_uses_names_and_actual_shapes() {
        let d84 = vec![0.0; 84 * 5];
        let d85 = vec![0.0; 21 * 85];
        let s84 = [1, 84, 5];
        let s85 = [1, 21, 85];
        let u = TensorView::new("output0", &s84, &d84).unwrap();
        let y = TensorView::new("output", &s85, &d85).unwrap();
        assert_eq!(
            DecoderBinding::select(&[u], (32, 32)).unwrap().layout,
            OutputLayout::Ultralytics
        );
        let b = DecoderBinding::select(&[u, y], (32, 32)).unwrap();
        assert_eq!(
            (b.layout, b.outputs.clone()),
            (OutputLayout::Ultralytics, vec![0])
        );
        assert_eq!(
            DecoderBinding::select(&[y], (32, 32)).unwrap().layout,
            OutputLayout::YOLOX
        );
        // The YOLOX cell count depends on the input size.
        let err = DecoderBinding::select(&[y], (64, 64)).unwrap_err();
        assert!(
            err.to_string()
                .contains("yolox needs an output [1, 84, 85]"),
            "{err}"
        );
        // SSD by name, in any order, `:0` suffix, optional count.
        let (bs, cs) = ([1, 2, 4], [1, 2]);
        let zeros = [0.0f32; 8];
        let boxes = TensorView::new("detection_boxes:0", &bs, &zeros).unwrap();
        let scores = TensorView::new("detection_scores:0", &cs, &zeros[..2]).unwrap();
        let classes = TensorView::new("detection_classes:0", &cs, &zeros[..2]).unwrap();
        let b = DecoderBinding::select(&[scores, classes, boxes], (300, 300)).unwrap();
        assert_eq!((b.layout, b.outputs), (OutputLayout::TfSsd, vec![2, 1, 0]));
        let err =
            DecoderBinding::bind(OutputLayout::TfSsd, &[scores, boxes], (300, 300)).unwrap_err();
        assert!(
            err.to_string()
                .contains("tf-ssd needs an output detection_classes"),
            "{err}"
        );
    }

    #[test]
    fn layout_names_round_trip() {
        for l in [
            OutputLayout::Ultralytics,
            OutputLayout::YOLOX,
            OutputLayout::TfSsd,
        ] {
            assert_eq!(l.name().parse::<OutputLayout>().unwrap(), l);
        }
        assert!("detr".parse::<OutputLayout>().is_err());
    }
}
