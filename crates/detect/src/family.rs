//! The detector-family contract ([`DetectorFamily`]) and the handle callers pass around
//! ([`OutputLayout`]).
//!
//! A family is everything ardet needs to know about one export format: the names the user
//! writes for it, how its outputs are recognised, the input tensor it expects, how its raw
//! outputs decode into [`Candidate`]s and its post-processing defaults. Each built-in family is
//! one file under `families/`, listed once in [`FAMILIES`](crate::FAMILIES); nothing else in the crate names a
//! family.

use crate::decode::{Candidate, TensorView, describe_outputs};
use crate::error::{Error, Result};
use crate::input::{ElementType, InputSpec};
use crate::nms::Postprocess;

/// One detector family (an export format): names, recognition, preprocessing, decoding and
/// post-processing.
///
/// Implementations are stateless descriptions (unit structs or constant parameters) living in
/// a `static`, so every method takes `&self` and the trait is object safe: the registry is a
/// `static` slice of `&dyn DetectorFamily` ([`FAMILIES`](crate::FAMILIES)) and [`OutputLayout`] is a copyable
/// handle to one entry. The crate docs walk through adding a family.
pub trait DetectorFamily: Send + Sync + std::fmt::Debug {
    /// The canonical name, for messages and `--layout` (`ultralytics`, `yolox`, `tf-ssd`).
    /// Unique across the registry: [`OutputLayout`]s compare by it.
    fn name(&self) -> &'static str;

    /// Further names `--layout` accepts (`yolov8`, `yolo11`, `ssd`); none by default.
    fn aliases(&self) -> &'static [&'static str] {
        &[]
    }

    /// Binds the family to `outputs` (the tensors a probe inference actually returned) for an
    /// `input_size` = (width, height) tensor: the indices of the outputs its decoder reads, in
    /// the order [`DetectorFamily::decode`] asks for them (see [`BoundOutputs::get`]). `Err`
    /// says why the outputs do not fit (e.g. `ultralytics needs an output [1, 84, N]`); the
    /// caller adds the list of outputs. Used as is for an explicit `--layout` override.
    fn bind(
        &self,
        outputs: &[TensorView<'_>],
        input_size: (u32, u32),
    ) -> std::result::Result<Vec<usize>, String>;

    /// Whether `outputs` look like this family's, for the automatic choice
    /// ([`crate::DecoderBinding::select`]). The default is [`DetectorFamily::bind`]'s answer
    /// as a [`Recognition::ByShape`]; a family recognised by its output names returns
    /// [`Recognition::ByName`], which wins over any shape match.
    fn recognise(&self, outputs: &[TensorView<'_>], input_size: (u32, u32)) -> Recognition {
        match self.bind(outputs, input_size) {
            Ok(indices) => Recognition::ByShape(indices),
            Err(reason) => Recognition::No(reason),
        }
    }

    /// The family's usual preprocessing for a `width x height` tensor (channel order,
    /// normalisation, letterbox or stretch, padding). The tensor layout (NCHW / NHWC) and
    /// element type are then overridden by what the model declares
    /// ([`InputSpec::for_layout`]).
    fn input_spec(&self, width: u32, height: u32) -> InputSpec;

    /// Appends every candidate with score `> score_threshold` to `out`, in the pixels of the
    /// `input_size` = (width, height) input tensor. `outputs` are the tensors
    /// [`DetectorFamily::bind`] chose, by role.
    fn decode(
        &self,
        outputs: &BoundOutputs<'_, '_>,
        input_size: (u32, u32),
        score_threshold: f32,
        out: &mut Vec<Candidate>,
    ) -> Result<()>;

    /// The family's score threshold, NMS and top-K defaults ([`Postprocess::for_layout`]).
    fn postprocess(&self) -> Postprocess;
}

/// A family's answer to "are these your outputs?" ([`DetectorFamily::recognise`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Recognition {
    /// The outputs carry this family's names; the output indices as [`DetectorFamily::bind`]
    /// returns them. The first family answering this wins, before any shape match.
    ByName(Vec<usize>),
    /// The outputs have this family's shapes; the output indices. The first such family (in
    /// registry order) wins when no family recognises the outputs by name.
    ByShape(Vec<usize>),
    /// Not this family's outputs, and why (listed in the error when no family fits).
    No(String),
}

/// The outputs a [`DetectorFamily`] was bound to, by role (the order of the indices
/// [`DetectorFamily::bind`] returned).
#[derive(Debug, Clone, Copy)]
pub struct BoundOutputs<'b, 'a> {
    family: &'static str,
    indices: &'b [usize],
    outputs: &'b [TensorView<'a>],
}

impl<'b, 'a> BoundOutputs<'b, 'a> {
    pub(crate) fn new(
        family: &'static str,
        indices: &'b [usize],
        outputs: &'b [TensorView<'a>],
    ) -> Self {
        BoundOutputs {
            family,
            indices,
            outputs,
        }
    }

    /// How many roles are bound.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether no role is bound.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The output bound to `role`; [`Error::UnsupportedOutputs`] when the binding has no such
    /// role or points past the outputs given.
    pub fn get(&self, role: usize) -> Result<&'b TensorView<'a>> {
        self.indices
            .get(role)
            .and_then(|&i| self.outputs.get(i))
            .ok_or_else(|| Error::UnsupportedOutputs {
                outputs: describe_outputs(self.outputs),
                reason: format!("{} decoder bound to a missing output", self.family),
            })
    }
}

/// How a model's outputs are laid out, i.e. which [`DetectorFamily`] reads them: a copyable
/// handle to a family, usually an entry of [`FAMILIES`](crate::FAMILIES).
///
/// The built-in families have constants ([`OutputLayout::Ultralytics`],
/// [`OutputLayout::YOLOX`], [`OutputLayout::TfSsd`]); any registered family is reached by name
/// (`"yolo11".parse::<OutputLayout>()`). Two layouts are equal when their families have the
/// same [`DetectorFamily::name`]. `Debug` prints the family (`Ultralytics`,
/// `Yolox { strides: [8, 16, 32] }`, `TfSsd`).
#[derive(Clone, Copy)]
pub struct OutputLayout {
    family: &'static dyn DetectorFamily,
}

impl OutputLayout {
    /// A handle to `family` (a registered one, or one of the caller's own for
    /// [`crate::DecoderBinding::bind`]; only [`FAMILIES`](crate::FAMILIES) take part in the automatic choice and
    /// in parsing).
    pub const fn new(family: &'static dyn DetectorFamily) -> Self {
        OutputLayout { family }
    }

    /// The family.
    pub fn family(&self) -> &'static dyn DetectorFamily {
        self.family
    }

    /// A short name for messages and the CLI: `ultralytics`, `yolox`, `tf-ssd`
    /// ([`DetectorFamily::name`]).
    pub fn name(&self) -> &'static str {
        self.family.name()
    }
}

impl PartialEq for OutputLayout {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for OutputLayout {}

impl std::fmt::Debug for OutputLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.family.fmt(f)
    }
}

impl InputSpec {
    /// The usual preprocessing of a model family ([`crate::DetectorFamily::input_spec`]; the
    /// paper is silent, these follow each family's reference export: [`InputSpec::yolox`],
    /// [`InputSpec::ultralytics`], [`InputSpec::tf_ssd`]), for the tensor size, layout and
    /// element type the model declares.
    pub fn for_layout(
        output: &OutputLayout,
        width: u32,
        height: u32,
        layout: ardet_orient::Layout,
        element: ElementType,
    ) -> Self {
        let mut spec = output.family().input_spec(width, height);
        spec.tensor.layout = layout;
        spec.element = element;
        spec
    }
}

impl Postprocess {
    /// Each layout's usual settings ([`crate::DetectorFamily::postprocess`]; the paper is silent,
    /// these are the decodes its reference exports document). The built-in families: YOLOX
    /// score > 0.1, class-agnostic NMS at IoU 0.45; Ultralytics score > 0.25, class-aware NMS
    /// at IoU 0.7; TF-OD-API SSD score > 0.3 (the graph already ran NMS). All keep the top 10.
    pub fn for_layout(layout: &OutputLayout) -> Self {
        layout.family().postprocess()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn every_registered_name_and_alias_parses_to_its_family_and_is_unique() {
        let mut seen = Vec::new();
        for layout in OutputLayout::registered() {
            let family = layout.family();
            for name in std::iter::once(family.name()).chain(family.aliases().iter().copied()) {
                assert!(!seen.contains(&name), "{name} is registered twice");
                seen.push(name);
                assert_eq!(name.parse::<OutputLayout>().unwrap(), layout, "{name}");
            }
        }
        // The built-in names, in registry order (a new family appends its own).
        assert_eq!(
            seen[..6],
            ["ultralytics", "yolov8", "yolo11", "yolox", "tf-ssd", "ssd"]
        );
        let err = "detr".parse::<OutputLayout>().unwrap_err().to_string();
        assert!(
            err.contains("unknown layout \"detr\" (expected ultralytics, yolox"),
            "{err}"
        );
        for layout in OutputLayout::registered() {
            assert!(err.contains(layout.name()), "{err}");
        }
    }

    #[test]
    fn every_registered_family_has_valid_defaults() {
        for layout in OutputLayout::registered() {
            let family = layout.family();
            family.postprocess().validate().unwrap();
            family.input_spec(64, 32).validate().unwrap();
            assert_eq!(family.input_spec(64, 32).size(), (64, 32), "{layout:?}");
        }
    }

    #[test]
    fn debug_prints_the_family() {
        assert_eq!(format!("{:?}", OutputLayout::Ultralytics), "Ultralytics");
        assert_eq!(
            format!("{:?}", OutputLayout::YOLOX),
            "Yolox { strides: [8, 16, 32] }"
        );
        assert_eq!(format!("{:?}", OutputLayout::TfSsd), "TfSsd");
    }
}
