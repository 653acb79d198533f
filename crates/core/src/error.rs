//! The error type of `ardet-core`.

use std::error::Error as StdError;

/// Which stage of the pipeline an error came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum StageKind {
    /// [`crate::Orientation`].
    Orientation,
    /// [`crate::Detector`].
    Detector,
    /// [`crate::ScaleFilter`].
    ScaleFilter,
    /// [`crate::SemanticMap`].
    SemanticMap,
    /// [`crate::Fuser`].
    Fuser,
    /// [`crate::ObjectStage`].
    Objects,
}

impl std::fmt::Display for StageKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            StageKind::Orientation => "orientation",
            StageKind::Detector => "detector",
            StageKind::ScaleFilter => "scale filter",
            StageKind::SemanticMap => "semantic map",
            StageKind::Fuser => "fuser",
            StageKind::Objects => "object stage",
        };
        f.write_str(name)
    }
}

/// Everything that can go wrong in `ardet-core`: invalid input rejected at the boundary, or an
/// error raised by a stage implementation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value that must be finite is NaN or infinite.
    #[error("{field} is not finite (got {value})")]
    NonFinite {
        /// The offending field, e.g. `intrinsics.fx` or `points_in_world[17].y`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A value that must be strictly positive is zero or negative.
    #[error("{field} must be > 0 (got {value})")]
    NotPositive {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A rotation matrix that is not orthonormal with determinant +1.
    #[error("{field} is not a rotation: {reason}")]
    NotARotation {
        /// The offending field.
        field: String,
        /// What is wrong (orthogonality error or determinant).
        reason: String,
    },
    /// A vector that must be non-zero (gravity, a direction) is zero.
    #[error("{field} is a zero vector")]
    ZeroVector {
        /// The offending field.
        field: String,
    },
    /// A box whose corners are out of order (x1 < x0 or y1 < y0).
    #[error("{field}: box corners out of order ({x0}, {y0}, {x1}, {y1})")]
    InvalidBox {
        /// The offending field.
        field: String,
        /// Left edge.
        x0: f64,
        /// Top edge.
        y0: f64,
        /// Right edge.
        x1: f64,
        /// Bottom edge.
        y1: f64,
    },
    /// A probability outside `[0, 1]`.
    #[error("{field} must lie in [0, 1] (got {value})")]
    NotAProbability {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// An image buffer whose length does not match its declared size.
    #[error(
        "image buffer holds {len} bytes, but {width}x{height} RGB with stride {stride} needs {needed}"
    )]
    ImageSize {
        /// Declared width in pixels.
        width: u32,
        /// Declared height in pixels.
        height: u32,
        /// Declared row stride in bytes.
        stride: usize,
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        len: usize,
    },
    /// A plane of an image whose stride or size does not fit its declared dimensions.
    #[error("image plane {plane}: {field} {reason}")]
    ImagePlane {
        /// The plane: `y`, `u`, `v` or `uv` (the interleaved chroma of NV12/NV21).
        plane: &'static str,
        /// The field at fault: `data`, `row_stride`, `pixel_stride` or `width/height`.
        field: &'static str,
        /// What is wrong, with the numbers.
        reason: String,
    },
    /// A depth buffer whose length does not match its declared size.
    #[error("depth buffer holds {len} values, but {width}x{height} needs {needed}")]
    DepthSize {
        /// Declared width in pixels.
        width: u32,
        /// Declared height in pixels.
        height: u32,
        /// Values needed (`width · height`).
        needed: usize,
        /// Values given.
        len: usize,
    },
    /// A value outside the documented range of [`crate::limits`] (a coordinate beyond
    /// ±[`crate::limits::MAX_COORDINATE_M`], an image side beyond
    /// [`crate::limits::MAX_IMAGE_SIDE`], ...).
    #[error("{field} = {} is out of range: {limit}", readable_number(*value))]
    OutOfRange {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
        /// The limit it breaks, in words (e.g. `|x| ≤ 1e7 m (ardet_core::limits::MAX_COORDINATE_M)`).
        limit: String,
    },
    /// An unknown COCO category id or name.
    #[error("unknown COCO category {what}")]
    UnknownCategory {
        /// The id or name that was looked up, as written.
        what: String,
    },
    /// An error raised by a stage implementation.
    #[error("{stage} failed: {source}")]
    Stage {
        /// The stage that failed.
        stage: StageKind,
        /// The stage's own error.
        #[source]
        source: Box<dyn StdError + Send + Sync + 'static>,
    },
}

impl Error {
    /// Wraps a stage implementation's own error, so that it can travel through [`crate::Pipeline`].
    pub fn stage(
        stage: StageKind,
        source: impl Into<Box<dyn StdError + Send + Sync + 'static>>,
    ) -> Self {
        Error::Stage {
            stage,
            source: source.into(),
        }
    }
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Rejects NaN and infinity, naming the field.
/// A number as a person reads it: plain up to 1e15, scientific beyond (`1e29`, not 30 digits).
pub fn readable_number(v: f64) -> String {
    if v.is_finite() && v.abs() >= 1e15 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

pub(crate) fn check_finite(field: impl FnOnce() -> String, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            field: field(),
            value,
        })
    }
}

/// Rejects non-finite, zero and negative values, naming the field.
pub(crate) fn check_positive(field: impl Fn() -> String, value: f64) -> Result<f64> {
    check_finite(&field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotPositive {
            field: field(),
            value,
        })
    }
}
