//! The error type of `ardet-orient`.

/// Everything `ardet-orient` rejects. Nothing in this crate panics on user data: a bad
/// argument comes back as one of these, naming the argument or field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OrientError {
    /// Invalid intrinsics, pose or frame, as `ardet-core` reports it.
    #[error(transparent)]
    Core(#[from] ardet_core::Error),
    /// A value that must be finite is NaN or infinite.
    #[error("{field} is not finite (got {value})")]
    NonFinite {
        /// The offending field, e.g. `roll_rad` or `dst_from_src[0][2]`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A value outside the range it must lie in.
    #[error("{field} = {value} is outside {expected}")]
    OutOfRange {
        /// The offending field, e.g. `min_tilt_deg` or `spec.std[1]`.
        field: String,
        /// The value found.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// An affine whose linear part is singular, or so close to singular that its inverse
    /// cannot be represented.
    #[error("{field} is not invertible ({reason})")]
    NotInvertible {
        /// The offending argument.
        field: String,
        /// Why (determinant, size of the inverse, last row).
        reason: String,
    },
    /// A zero width or height where an image or tensor must have pixels.
    #[error("{field} has zero size ({width}x{height})")]
    EmptySize {
        /// The offending argument.
        field: String,
        /// Width found.
        width: u32,
        /// Height found.
        height: u32,
    },
    /// A size beyond what the warp's fixed-point coordinates or `u32` canvases can hold.
    #[error("{field} is too large ({width}x{height}; at most {max} per side)")]
    TooLarge {
        /// The offending argument.
        field: String,
        /// Width found (or needed).
        width: u64,
        /// Height found (or needed).
        height: u64,
        /// The largest accepted side.
        max: u64,
    },
    /// An output buffer whose length does not match the requested size.
    #[error("{field} holds {got} elements, but {expected} are needed")]
    BufferSize {
        /// The offending argument.
        field: String,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A pixel rectangle that is inverted or does not fit in its image.
    #[error("{field} = [{x0}, {x1}) x [{y0}, {y1}) does not fit in {width}x{height}")]
    InvalidRect {
        /// The offending argument.
        field: String,
        /// Left edge.
        x0: u32,
        /// Top edge.
        y0: u32,
        /// Right edge (exclusive).
        x1: u32,
        /// Bottom edge (exclusive).
        y1: u32,
        /// Width of the image it must fit in.
        width: u32,
        /// Height of the image it must fit in.
        height: u32,
    },
}

/// Rejects NaN and infinity, naming the field.
pub(crate) fn check_finite(field: impl FnOnce() -> String, value: f64) -> Result<f64, OrientError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(OrientError::NonFinite {
            field: field(),
            value,
        })
    }
}
