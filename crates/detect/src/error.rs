//! The error type of `ardet-detect`.

use std::path::PathBuf;

/// Everything that can go wrong while loading or running a detector.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The ONNX Runtime shared library was not found anywhere ardet looked.
    #[error(
        "the ONNX Runtime shared library was not found (looked at: {searched}); install it with \
         `pip install onnxruntime==1.31.1` and set ORT_DYLIB_PATH to the wheel's \
         `onnxruntime/capi/libonnxruntime.so.1.31.1` (or pass the path explicitly)"
    )]
    RuntimeNotFound {
        /// Every place that was tried, `; `-separated.
        searched: String,
    },
    /// The ONNX Runtime shared library exists but could not be loaded or initialised.
    #[error(
        "could not load the ONNX Runtime shared library {path}: {reason} (ardet needs ONNX \
         Runtime 1.31: `pip install onnxruntime==1.31.1`)"
    )]
    RuntimeLoad {
        /// The library file.
        path: PathBuf,
        /// ONNX Runtime's or the loader's message.
        reason: String,
    },
    /// The model file could not be read or parsed (missing, truncated, not ONNX).
    #[error("could not load ONNX model {path}: {reason}")]
    ModelLoad {
        /// The model file.
        path: PathBuf,
        /// ONNX Runtime's message.
        reason: String,
    },
    /// The model's input is not a single image tensor ardet can fill.
    #[error("unsupported model input: {reason}")]
    UnsupportedInput {
        /// What is wrong, with the input's name and declared shape.
        reason: String,
    },
    /// The model's outputs fit none of the decoders ([`crate::OutputLayout`]).
    #[error("the model's outputs fit no decoder ({outputs}): {reason}")]
    UnsupportedOutputs {
        /// Every output as `name [d0, d1, …]`, `; `-separated, with the shapes actually returned.
        outputs: String,
        /// Why each decoder declined.
        reason: String,
    },
    /// An output tensor has the wrong shape for the layout it is decoded as.
    #[error("output {output}: expected {expected}, got shape {shape:?}")]
    OutputShape {
        /// The output's name.
        output: String,
        /// The shape the decoder needs.
        expected: String,
        /// The shape found.
        shape: Vec<usize>,
    },
    /// An output holds a value no detector can mean (NaN, infinity).
    #[error("output {output}[{index}] is not finite (got {value})")]
    NonFiniteOutput {
        /// The output's name.
        output: String,
        /// Flat index of the value.
        index: usize,
        /// The value found.
        value: f32,
    },
    /// ONNX Runtime failed while running the model.
    #[error("inference failed: {reason}")]
    Inference {
        /// ONNX Runtime's message.
        reason: String,
    },
    /// A configuration value out of range.
    #[error("invalid configuration {field}: {reason}")]
    InvalidConfig {
        /// The offending field, e.g. `postprocess.score_threshold`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The frame carries no image.
    #[error("frame {frame_index} has no image: the ONNX detector needs pixels")]
    MissingImage {
        /// The frame's index.
        frame_index: u64,
    },
    /// The upright view does not map the frame into a usable canvas.
    #[error("invalid upright view: {reason}")]
    InvalidView {
        /// What is wrong.
        reason: String,
    },
    /// The preprocessing (tensor spec, letterbox, warp) rejected its input.
    #[error("preprocessing failed: {source}")]
    Preprocess {
        /// `ardet-orient`'s error.
        #[source]
        source: ardet_orient::OrientError,
    },
}

/// `Result` with this crate's [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<Error> for ardet_core::Error {
    fn from(e: Error) -> Self {
        ardet_core::Error::stage(ardet_core::StageKind::Detector, e)
    }
}
