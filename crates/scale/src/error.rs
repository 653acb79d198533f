//! The error type of `ardet-scale`.

use std::fmt;
use std::path::PathBuf;

use ardet_core::Category;

/// Which `[[category]]` entry of a scale database file an error is about.
///
/// Displays as `category[2] ("chair", line 14)`: the 0-based position of the entry among the
/// file's `[[category]]` tables, the key it was written with (when it has a readable one) and
/// the 1-based line of its `[[category]]` header.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct EntryRef {
    /// 0-based position among the file's `[[category]]` tables.
    pub index: usize,
    /// The entry's `name` (quoted) or `id = N` as written, when it has one of the right type.
    pub key: Option<String>,
    /// 1-based line of the entry in the file.
    pub line: usize,
}

impl fmt::Display for EntryRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.key {
            Some(key) => write!(f, "category[{}] ({key}, line {})", self.index, self.line),
            None => write!(f, "category[{}] (line {})", self.index, self.line),
        }
    }
}

/// Everything that can go wrong in `ardet-scale`: a scale database that cannot be read or is
/// invalid (each variant names the file — its `origin` — and the entry), a category the
/// database lacks, or an invalid filter configuration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScaleError {
    /// The file could not be read.
    #[error("cannot read scale database {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML, or its top level is not a list of `[[category]]` tables.
    #[error("scale database {origin}: {message}")]
    Toml {
        /// The file (or other origin) of the text.
        origin: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// The file has no `[[category]]` entry at all.
    #[error("scale database {origin} has no [[category]] entries")]
    Empty {
        /// The file.
        origin: String,
    },
    /// An entry names a category that is not one of the 80 COCO detection categories.
    #[error("scale database {origin}, {entry}: unknown COCO category {what}")]
    UnknownCategory {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The name or id as written.
        what: String,
    },
    /// An entry has both `name` and `id`.
    #[error("scale database {origin}, {entry}: give either `name` or `id`, not both")]
    NameAndId {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
    },
    /// An entry lacks a required field (`name`/`id`, `width` or `height`).
    #[error("scale database {origin}, {entry}: missing `{field}`")]
    MissingField {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The missing field (`name or id`, `width` or `height`).
        field: &'static str,
    },
    /// An entry has a field this format does not know (a typo such as `widht`).
    #[error(
        "scale database {origin}, {entry}: unknown field `{field}` (expected name or id, width, height)"
    )]
    UnknownField {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The field as written.
        field: String,
    },
    /// A field has the wrong type or shape (e.g. `width = 0.5` instead of `[min, max]`).
    #[error("scale database {origin}, {entry}: `{field}` must be {expected} (got {found})")]
    WrongType {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The field.
        field: &'static str,
        /// What it must be.
        expected: &'static str,
        /// What was found.
        found: String,
    },
    /// Two entries describe the same category (by name or by id).
    #[error("scale database {origin}, {entry}: {category} is already given by {first}")]
    Duplicate {
        /// The file.
        origin: String,
        /// The second entry.
        entry: EntryRef,
        /// The first entry for the same category.
        first: EntryRef,
        /// The category.
        category: Category,
    },
    /// A bound is NaN or infinite.
    #[error("scale database {origin}, {entry}: {field} is not finite (got {value})")]
    NonFinite {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The bound, e.g. `width[0]`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A bound is negative.
    #[error("scale database {origin}, {entry}: {field} must be >= 0 m (got {value})")]
    Negative {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The bound, e.g. `height[0]`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A bound beyond [`ardet_core::limits::MAX_OBJECT_SIZE_M`] (the map uses the bounds as
    /// neighbourhood radii, so an absurd bound makes every query scan the whole map).
    #[error(
        "scale database {origin}, {entry}: {field} must be <= {max:e} m (got {}; ardet_core::limits::MAX_OBJECT_SIZE_M)",
        ardet_core::limits::readable_number(*value),
        max = ardet_core::limits::MAX_OBJECT_SIZE_M
    )]
    TooLarge {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// The bound, e.g. `width[1]`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A range whose minimum exceeds its maximum.
    #[error("scale database {origin}, {entry}: {field} has min {min} > max {max}")]
    MinAboveMax {
        /// The file.
        origin: String,
        /// The entry.
        entry: EntryRef,
        /// `width` or `height`.
        field: &'static str,
        /// The minimum found.
        min: f64,
        /// The maximum found.
        max: f64,
    },
    /// A detection's category is not in the database in use.
    #[error(
        "category {:?} (COCO id {}) is not in the scale database {origin}",
        category.name(),
        category.coco_id()
    )]
    NotInDatabase {
        /// The category looked up.
        category: Category,
        /// The database's origin (its file, or `shipped`).
        origin: String,
    },
    /// The geometry source is the depth image, but the frame has none.
    #[error(
        "frame {frame} has no depth image, but the scale filter's geometry source is `depth` (use `points`, or give the frame a depth map)"
    )]
    NoDepth {
        /// The frame's index.
        frame: u64,
    },
    /// An invalid [`crate::ScaleFilterConfig`] value.
    #[error("scale filter config: {field} must be {expected} (got {value})")]
    InvalidConfig {
        /// The field, e.g. `penalty`.
        field: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value found.
        value: f64,
    },
}
