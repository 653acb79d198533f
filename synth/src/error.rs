//! The error type of `ardet-synth`.

use std::path::PathBuf;

/// Everything that can go wrong while generating, writing or reading synthetic sessions.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SynthError {
    /// An I/O error on a named file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// An OBJ file that cannot be used, with the reason.
    #[error("OBJ {path}: {reason}")]
    Obj {
        /// The OBJ file.
        path: PathBuf,
        /// Why it was refused.
        reason: String,
    },
    /// A furniture manifest (TOML) that cannot be used.
    #[error("manifest {path}: {reason}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A bad session file: names the file, the line (1-based, 0 when not line-oriented) and
    /// the field.
    #[error("{}", ardet_session::error::format_location(path, *line, field, reason))]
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
    /// A configuration value out of its valid range.
    #[error("config {field}: {reason}")]
    Config {
        /// The configuration field.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Generation could not satisfy its constraints (e.g. no free floor for a camera).
    #[error("generation failed: {reason}")]
    Generation {
        /// What failed.
        reason: String,
    },
    /// A trajectory file that cannot be used.
    #[error("trajectory {path}:{line}: {reason}")]
    Trajectory {
        /// The trajectory file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An image could not be encoded or decoded.
    #[error("image {path}: {reason}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// An error from `ardet-core` (invalid intrinsics, box, pose).
    #[error(transparent)]
    Core(#[from] ardet_core::Error),
    /// Generating or writing one room of a data set failed.
    #[error("room {index}: {source}")]
    Room {
        /// The room's index in its data set.
        index: usize,
        /// What failed.
        source: Box<SynthError>,
    },
    /// The simulated detector's parameters are invalid.
    #[error(transparent)]
    SimDetector(#[from] crate::sim_detector::SimDetectorError),
    /// A session file could not be written or read.
    #[error(transparent)]
    Session(#[from] ardet_session::SessionError),
    /// An error from `ardet-orient` (the upright virtual view).
    #[error(transparent)]
    Orient(#[from] ardet_orient::OrientError),
}

/// `Result` with [`SynthError`].
pub type Result<T> = std::result::Result<T, SynthError>;

pub(crate) fn io_err(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SynthError {
    let path = path.into();
    move |source| SynthError::Io { path, source }
}

pub(crate) fn config_err(field: &str, reason: impl Into<String>) -> SynthError {
    SynthError::Config {
        field: field.to_owned(),
        reason: reason.into(),
    }
}
