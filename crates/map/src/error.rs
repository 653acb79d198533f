//! The error type of `ardet-map`.

use std::path::PathBuf;

use ardet_core::Category;

/// Everything that can go wrong in `ardet-map`: an invalid configuration, an observation the map
/// cannot use, or a map file that cannot be read back.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// A detection's category has no range in the map's scale table (spec §5.2.5: a detection
    /// whose category the database lacks is an error naming the category).
    #[error(
        "category {:?} (COCO id {}) is not in the map's scale table",
        category.name(),
        category.coco_id()
    )]
    UnknownCategory {
        /// The category that was looked up.
        category: Category,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{field} is not finite (got {value})")]
    NonFinite {
        /// The offending field, e.g. `observations[2].geometry.loc.y`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A coordinate beyond ±[`ardet_core::limits::MAX_COORDINATE_M`].
    #[error(
        "{field} = {} is out of range: |x| ≤ {max:e} m (ardet_core::limits::MAX_COORDINATE_M)",
        ardet_core::limits::readable_number(*value),
        max = ardet_core::limits::MAX_COORDINATE_M
    )]
    CoordinateOutOfRange {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A probability outside `[0, 1]`.
    #[error("{field} must lie in [0, 1] (got {value})")]
    NotAProbability {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// An observation whose `loc` coincides with the camera centre: `d = 0`, so neither the view
    /// direction `v_in` nor the scale `s_in = round(log2 d)` exists.
    #[error("{field} coincides with the camera centre (d = 0): no view direction or scale")]
    LocAtCamera {
        /// The offending field.
        field: String,
    },
    /// A configuration value out of its domain.
    #[error("invalid map configuration: {field} {reason} (got {value})")]
    InvalidConfig {
        /// The offending field of [`crate::MapConfig`].
        field: String,
        /// What the value must be.
        reason: &'static str,
        /// The value found.
        value: f64,
    },
    /// Reading or writing a map file failed.
    #[error("I/O error: {source}")]
    Io {
        /// The underlying error.
        #[from]
        source: std::io::Error,
    },
    /// The input does not start with the map file's magic bytes.
    #[error("not an ardet map file (magic bytes {found:02x?}, expected {expected:02x?})")]
    NotAMapFile {
        /// The first bytes found (fewer when the input is shorter).
        found: Vec<u8>,
        /// The magic bytes of a map file.
        expected: &'static [u8],
    },
    /// A map file of a format version this build does not read.
    #[error(
        "unsupported map file version {found} (this build reads version {oldest} up to version \
         {supported})"
    )]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The oldest version this build reads.
        oldest: u32,
        /// The newest version this build reads, the one it writes.
        supported: u32,
    },
    /// Extension sections that cannot be saved: two share a tag, or there are more than
    /// `u32::MAX`.
    #[error("invalid map file sections: {reason}")]
    InvalidSections {
        /// What is wrong, naming the tag.
        reason: String,
    },
    /// The input ended before the length its header announces.
    #[error("truncated map file: {expected_bytes} bytes announced, only {found_bytes} present")]
    Truncated {
        /// Total bytes the header announces (header, payload and checksum).
        expected_bytes: u64,
        /// Bytes actually present.
        found_bytes: u64,
    },
    /// Bytes follow the checksum.
    #[error("map file has trailing data after its {expected_bytes} announced bytes")]
    TrailingData {
        /// Total bytes the header announces.
        expected_bytes: u64,
    },
    /// The stored checksum does not match the contents.
    #[error("map file checksum mismatch (stored {stored:#010x}, computed {computed:#010x})")]
    ChecksumMismatch {
        /// CRC-32 stored in the file.
        stored: u32,
        /// CRC-32 of the bytes read.
        computed: u32,
    },
    /// The checksum matches but the contents are not a valid map (a file written by a
    /// different program, or a bug).
    #[error("corrupt map file at byte {offset}: {reason}")]
    Corrupt {
        /// Byte offset in the file where decoding failed.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
    /// An error while reading or writing the named file.
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: Box<MapError>,
    },
}

impl MapError {
    /// Attaches the file the error concerns.
    pub(crate) fn with_path(self, path: impl Into<PathBuf>) -> Self {
        MapError::File {
            path: path.into(),
            source: Box::new(self),
        }
    }
}
