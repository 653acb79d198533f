//! The error type of `ardet-objects`.

/// Everything that can go wrong in `ardet-objects`: a configuration out of its domain, a
/// detection the stage cannot use, or saved object state that cannot be read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObjectError {
    /// A configuration field outside its domain.
    #[error("object stage config {field} must be {expected} (got {value})")]
    InvalidConfig {
        /// The field, e.g. `confirm_hits`.
        field: &'static str,
        /// Its domain.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A detection's category has no range in the stage's scale table.
    #[error("detections[{index}]: category {name:?} is not in the object stage's scale table")]
    UnknownCategory {
        /// Position of the detection in the frame.
        index: usize,
        /// The category's COCO name.
        name: &'static str,
    },
    /// A non-finite value in a detection or the frame.
    #[error("{field} is not finite")]
    NonFinite {
        /// The field, e.g. `detections[2].geometry.loc`.
        field: String,
    },
    /// Saved object state that cannot be decoded.
    #[error("object state, byte {offset}: {reason}")]
    Corrupt {
        /// Offset within the object section.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
}
