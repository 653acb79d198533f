//! The error type of `ardet-realdata`.

use std::path::PathBuf;

/// Everything that can go wrong while reading the realdata folder or writing sessions.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RealdataError {
    /// An I/O error on a named file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file whose content breaks its format: names the file and the field.
    #[error("{path}: {field}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The field path, e.g. `objects[3].box_2d` (empty for the whole file).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// An error from the session format (writing or reading a session).
    #[error(transparent)]
    Session(#[from] ardet_session::SessionError),
    /// An error from `ardet-orient` (the upright view).
    #[error(transparent)]
    Orient(#[from] ardet_orient::OrientError),
    /// An error from `ardet-core` (intrinsics, boxes).
    #[error(transparent)]
    Core(#[from] ardet_core::Error),
}

/// `Result` with [`RealdataError`].
pub type Result<T> = std::result::Result<T, RealdataError>;

pub(crate) fn io_err(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> RealdataError {
    let path = path.into();
    move |source| RealdataError::Io { path, source }
}

pub(crate) fn format_err(
    path: impl Into<PathBuf>,
    field: impl Into<String>,
    reason: impl Into<String>,
) -> RealdataError {
    RealdataError::Format {
        path: path.into(),
        field: field.into(),
        reason: reason.into(),
    }
}
