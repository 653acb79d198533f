//! Output decoders: raw model outputs → scored boxes in the model input tensor's pixels.
//!
//! Pure functions on slices, so they are tested without ONNX Runtime. Each decoder reads the
//! shapes of the tensors the model actually returned (some files declare wrong ones), checks
//! them, and rejects NaN or infinite values with an error naming the output and the index.

use ardet_core::Category;

use crate::error::{Error, Result};

/// Number of classes of a COCO-80 detector.
pub const COCO_CLASSES: usize = 80;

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

    /// The value at row-major `index`; [`Error::NonFiniteOutput`] naming the output and the
    /// index when it is NaN or infinite (decoders read through this).
    ///
    /// # Panics
    ///
    /// When `index` is not below `data.len()` (decoders check the shape first).
    pub fn value(&self, index: usize) -> Result<f32> {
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

/// `name [d0, d1, …]` for every output, `; `-separated.
pub fn describe_outputs(outputs: &[TensorView<'_>]) -> String {
    outputs
        .iter()
        .map(|t| format!("{} {:?}", t.name, t.shape))
        .collect::<Vec<_>>()
        .join("; ")
}

pub(crate) fn shape_error(t: &TensorView<'_>, expected: impl Into<String>) -> Error {
    Error::OutputShape {
        output: t.name.into(),
        expected: expected.into(),
        shape: t.shape.to_vec(),
    }
}

pub(crate) fn label_from_index(t: &TensorView<'_>, class: usize) -> Result<Category> {
    // `class < COCO_CLASSES` is guaranteed by the shape checks; keep the error anyway.
    Category::from_index(class).ok_or_else(|| shape_error(t, "80 COCO classes"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::binding::DecoderBinding;
    use crate::families::ultralytics::{decode_ultralytics, ultralytics_data};
    use crate::families::yolox::{YOLOX_STRIDES, decode_yolox};
    use crate::family::OutputLayout;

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
}
