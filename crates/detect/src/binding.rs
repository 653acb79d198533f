//! [`DecoderBinding`]: which family decodes a model's outputs — chosen from the outputs by the
//! registry ([`crate::FAMILIES`]) or forced by the caller — and which outputs it reads.

use crate::decode::{Candidate, TensorView, describe_outputs};
use crate::error::{Error, Result};
use crate::families::FAMILIES;
use crate::family::{BoundOutputs, OutputLayout, Recognition};

/// Which outputs feed the decoder: the layout and the output indices it reads, by role (one for
/// the YOLO layouts; boxes, classes, scores and optionally the count for
/// [`OutputLayout::TfSsd`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecoderBinding {
    /// The decoder.
    pub layout: OutputLayout,
    /// YOLO layouts: `[output]`; SSD: `[boxes, classes, scores]` or `[…, num_detections]`.
    pub outputs: Vec<usize>,
}

impl DecoderBinding {
    /// Chooses the decoder from the outputs' names and actual shapes, asking every family of
    /// the registry ([`crate::FAMILIES`], [`crate::DetectorFamily::recognise`]).
    ///
    /// Rules: the first family recognising the outputs by name wins (outputs named
    /// `detection_boxes`, `detection_classes` and `detection_scores`, any prefix, optional
    /// `:0` → [`OutputLayout::TfSsd`]); else the first, in registry order, recognising them by
    /// shape (the first output shaped `[1, 84, N]` → [`OutputLayout::Ultralytics`]; then the
    /// first shaped `[1, N, 85]` with `N` the YOLOX grid-cell count for `input_size` (width,
    /// height) → [`OutputLayout::YOLOX`]). Anything else is [`Error::UnsupportedOutputs`],
    /// naming every output and shape and why each family declined, in registry order.
    pub fn select(outputs: &[TensorView<'_>], input_size: (u32, u32)) -> Result<Self> {
        let mut by_shape = None;
        let mut reasons = Vec::new();
        for &family in FAMILIES {
            match family.recognise(outputs, input_size) {
                Recognition::ByName(indices) => {
                    return Ok(DecoderBinding {
                        layout: OutputLayout::new(family),
                        outputs: indices,
                    });
                }
                Recognition::ByShape(indices) => {
                    by_shape.get_or_insert(DecoderBinding {
                        layout: OutputLayout::new(family),
                        outputs: indices,
                    });
                }
                Recognition::No(reason) => reasons.push(reason),
            }
        }
        by_shape.ok_or_else(|| Error::UnsupportedOutputs {
            outputs: describe_outputs(outputs),
            reason: reasons.join("; "),
        })
    }

    /// Binds an explicitly chosen layout (an override) to the outputs, checking the shapes
    /// ([`crate::DetectorFamily::bind`]).
    pub fn bind(
        layout: OutputLayout,
        outputs: &[TensorView<'_>],
        input_size: (u32, u32),
    ) -> Result<Self> {
        layout
            .family()
            .bind(outputs, input_size)
            .map(|indices| DecoderBinding {
                layout,
                outputs: indices,
            })
            .map_err(|reason| Error::UnsupportedOutputs {
                outputs: describe_outputs(outputs),
                reason,
            })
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
        let bound = BoundOutputs::new(self.layout.name(), &self.outputs, outputs);
        self.layout
            .family()
            .decode(&bound, input_size, score_threshold, out)
    }
}
