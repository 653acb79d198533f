//! The simulated detector's error type.

use std::path::PathBuf;

/// Everything that can go wrong configuring the simulated detector.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimDetectorError {
    /// A numeric parameter outside its domain (negative rate, probability above 1, NaN, …).
    #[error("sim detector parameter `{field}` must be {expected} (got {value})")]
    InvalidParam {
        /// The field, e.g. `false_positives.object_prob`.
        field: String,
        /// The value found.
        value: f64,
        /// What the field accepts.
        expected: &'static str,
    },
    /// A label list or confusion-table row that cannot be used.
    #[error("sim detector parameter `{field}`: {reason}")]
    InvalidLabels {
        /// The field, e.g. `false_positives.small_labels` or `confuser[3] (cup)`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// TOML that does not parse or does not match the parameter schema (the message names the
    /// key and the line).
    #[error("cannot parse sim detector parameters from {origin}: {source}")]
    Parse {
        /// Where the text came from (a path, or a description).
        origin: String,
        /// The TOML error.
        source: Box<toml::de::Error>,
    },
    /// Parameters that cannot be written as TOML.
    #[error("cannot write sim detector parameters as TOML: {source}")]
    Serialize {
        /// The TOML error.
        source: Box<toml::ser::Error>,
    },
    /// Reading or writing a parameter file failed.
    #[error("cannot access sim detector parameter file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A validation error in parameters read from `origin`.
    #[error("{origin}: {source}")]
    InOrigin {
        /// Where the parameters came from.
        origin: String,
        /// The validation error.
        source: Box<SimDetectorError>,
    },
}

impl SimDetectorError {
    /// Attaches the source of the parameters to a validation error.
    pub(crate) fn in_origin(self, origin: &str) -> Self {
        SimDetectorError::InOrigin {
            origin: origin.to_owned(),
            source: Box::new(self),
        }
    }
}
