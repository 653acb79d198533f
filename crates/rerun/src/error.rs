//! The one error type of the crate.

use std::path::PathBuf;

/// Why a recording could not be created, logged to or finished.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RerunError {
    /// The output path is unusable (wrong extension, missing folder, a folder itself); checked
    /// before anything is written.
    #[error("--rerun {}: {reason}", path.display())]
    Path {
        /// The path as given.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The rerun SDK refused a call (serialisation, sink creation, flushing).
    #[error("rerun: {what}: {message}")]
    Sdk {
        /// What was being done.
        what: &'static str,
        /// The SDK's message.
        message: String,
    },
    /// A session name that cannot be an entity path part.
    #[error("session name {name:?}: {reason}")]
    SessionName {
        /// The name as given.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
}

impl RerunError {
    /// An SDK error while doing `what`.
    pub(crate) fn sdk(what: &'static str, e: impl std::fmt::Display) -> Self {
        RerunError::Sdk {
            what,
            message: e.to_string(),
        }
    }
}
