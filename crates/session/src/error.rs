//! The error type of `ardet-session`.

use std::path::PathBuf;

/// Everything that can go wrong while writing or reading a session folder.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    /// An I/O error on a named file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A bad session file: names the file, the line (1-based, 0 when not line-oriented) and
    /// the field.
    #[error("{}", format_location(path, *line, field, reason))]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 for whole-file JSON documents).
        line: usize,
        /// The field path, e.g. `world_from_camera.translation_m[2]`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A session file written by an unsupported format version.
    #[error("{path}: format version {found} is not supported (this reader reads {supported})")]
    Version {
        /// The file.
        path: PathBuf,
        /// Version found in the file.
        found: u64,
        /// Version this reader supports.
        supported: u64,
    },
    /// An image could not be encoded or decoded.
    #[error("image {path}: {reason}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// A stage failed on a frame while detections were being recorded.
    #[error("frame {frame}: {source}")]
    Stage {
        /// The frame index.
        frame: u64,
        /// The stage's error.
        source: ardet_core::Error,
    },
    /// An error from `ardet-core` (invalid intrinsics, box, pose).
    #[error(transparent)]
    Core(#[from] ardet_core::Error),
}

/// `Result` with [`SessionError`].
pub type Result<T> = std::result::Result<T, SessionError>;

/// `path:line: field: reason`, leaving out a line of 0 (a whole-file document) and an empty
/// field: how every file-format error of the project names its place.
///
/// ```
/// use std::path::Path;
/// use ardet_session::error::format_location;
/// assert_eq!(format_location(Path::new("f.jsonl"), 3, "p", "bad"), "f.jsonl:3: p: bad");
/// assert_eq!(format_location(Path::new("s.json"), 0, "", "bad"), "s.json: bad");
/// ```
pub fn format_location(path: &std::path::Path, line: usize, field: &str, reason: &str) -> String {
    let mut s = path.display().to_string();
    if line > 0 {
        s += &format!(":{line}");
    }
    if !field.is_empty() {
        s += &format!(": {field}");
    }
    s + ": " + reason
}

pub(crate) fn io_err(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SessionError {
    let path = path.into();
    move |source| SessionError::Io { path, source }
}
