//! Names and paths inside a session folder: the format name and version, the file names of
//! frame images and depth maps, and the rule that keeps every path inside its folder.

use std::path::{Path, PathBuf};

use crate::error::{Result, SessionError};

/// The format name in `session.json`.
pub const FORMAT_NAME: &str = "ardet-session";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u64 = 1;

/// The image file name of frame `index`.
pub fn image_file_name(index: u64) -> String {
    format!("images/{index:06}.png")
}

/// The depth map file name of frame `index`.
pub fn depth_file_name(index: u64) -> String {
    format!("depth/{index:06}.png")
}

/// Why `rel` is not a safe path inside a session folder (relative, `/`-separated, no `..`,
/// not absolute, not empty), or `None` when it is.
pub fn unsafe_relative_path(rel: &str) -> Option<&'static str> {
    use std::path::Component;
    if rel.is_empty() {
        return Some("empty path");
    }
    if rel.starts_with('/') || rel.contains('\\') || rel.contains(':') {
        return Some("absolute or not a '/'-separated relative path");
    }
    for c in Path::new(rel).components() {
        match c {
            Component::ParentDir => return Some("contains a '..' component"),
            Component::RootDir | Component::Prefix(_) => return Some("absolute path"),
            Component::CurDir | Component::Normal(_) => {}
        }
    }
    None
}

pub(crate) fn check_safe_path(field: &str, rel: &str) -> Result<()> {
    match unsafe_relative_path(rel) {
        None => Ok(()),
        Some(why) => Err(SessionError::Format {
            path: PathBuf::new(),
            line: 0,
            field: field.to_owned(),
            reason: format!("{rel:?}: {why} (session paths stay inside the session folder)"),
        }),
    }
}
