//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in `ardet-eval`.
///
/// Input errors name the file (or the in-memory source) and the JSON field, e.g.
/// `gt.json: annotations[17].bbox: expected 4 numbers`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The text is not JSON at all.
    #[error("{file}: not valid JSON: {source}")]
    Json {
        /// The file (or in-memory source name).
        file: String,
        /// The parser's message, with line and column.
        source: serde_json::Error,
    },
    /// A JSON field is missing, of the wrong type, or holds a value that is rejected
    /// (NaN, infinity, negative size, duplicate id, ...).
    #[error("{file}: {field}: {message}")]
    Field {
        /// The file (or in-memory source name).
        file: String,
        /// JSON path of the offending field, e.g. `annotations[17].bbox`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A detection names an image the ground truth does not have (pycocotools asserts
    /// "Results do not correspond to current coco set").
    #[error(
        "results[{index}].image_id: image {image_id} is not in the ground truth (pycocotools: \
         'Results do not correspond to current coco set')"
    )]
    UnknownResultImage {
        /// Position of the detection in the results list.
        index: usize,
        /// Its image id.
        image_id: i64,
    },
    /// A report could not be produced from the rows it was given.
    #[error("report: {message}")]
    Report {
        /// What is wrong.
        message: String,
    },
    /// A 3D box, score or threshold given to [`crate::boxes3d`] is rejected (not finite, a
    /// size ≤ 0, a score outside `[0, 1]`, ...).
    #[error("boxes3d: {field}: {message}")]
    Boxes3d {
        /// The offending field, e.g. `predictions[3].bbox.size`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The input of [`crate::tracking::evaluate_tracking`] (or of its assignment solver) is
    /// rejected: a non-finite box, `x1 < x0`, an id used twice in one frame, a threshold out
    /// of range. `field` names the sequence, the frame and the field, e.g.
    /// `sequences[1].frames[7].hyp[2].bbox`.
    #[error("tracking: {field}: {message}")]
    Tracking {
        /// Path of the offending value.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A PNG could not be encoded or written.
    #[error("{}: PNG: {source}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: image::ImageError,
    },
}

/// `Result` with this crate's [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub(crate) fn boxes3d(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Boxes3d {
            field: field.into(),
            message: message.into(),
        }
    }

    pub(crate) fn field(file: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Field {
            file: file.to_owned(),
            field: field.into(),
            message: message.into(),
        }
    }
}
