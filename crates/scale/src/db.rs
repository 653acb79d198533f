//! The per-category scale database (spec §5.2, paper §3.2 Table 1) and its TOML format.

use std::path::Path;
use std::sync::OnceLock;

use ardet_core::{Category, ScaleRange, ScaleTable};
use serde::Deserialize;
use toml::{Spanned, Table, Value};

use crate::error::{EntryRef, ScaleError};

/// The text of the shipped database, `crates/scale/data/coco_scale_db.toml`: all 80 COCO
/// categories, one line of rationale each. Useful as a starting point for a custom file.
pub const SHIPPED_TOML: &str = include_str!("../data/coco_scale_db.toml");

/// The origin that errors and [`ScaleDb::origin`] report for the shipped database.
pub const SHIPPED_ORIGIN: &str = "shipped coco_scale_db.toml";

/// The scale database: a validated [`ScaleTable`] plus the origin it was read from, so that a
/// lookup failure can say which database lacks the category.
///
/// The TOML format (spec §5.2) is a list of `[[category]]` tables, each with exactly one of
/// `name` (COCO name) or `id` (official COCO id) and both `width = [min_w, max_w]` and
/// `height = [min_h, max_h]` in metres (integers are accepted as numbers):
///
/// ```toml
/// [[category]]
/// name = "chair"          # COCO name (or `id = 62`)
/// width = [0.35, 1.0]     # metres
/// height = [0.6, 1.3]     # metres
/// ```
///
/// A file may list any subset of the 80 categories. Where the paper is silent this crate chose to
/// reject, each with an error naming the file and the entry: unknown fields in an entry (catches
/// typos such as `widht`), unknown top-level keys, and a file without any `[[category]]` entry
/// (it could only make every detection fail). A bound of exactly 0 is accepted.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleDb {
    table: ScaleTable,
    origin: String,
}

/// The top level of a database file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDb {
    #[serde(default)]
    category: Vec<Spanned<Table>>,
}

impl ScaleDb {
    /// The shipped default: all 80 COCO categories ([`SHIPPED_TOML`]). Parsed once per process.
    pub fn shipped() -> ScaleDb {
        static SHIPPED: OnceLock<ScaleDb> = OnceLock::new();
        SHIPPED
            .get_or_init(|| {
                // The shipped text is part of the crate, not user data; the unit test
                // `shipped_database_covers_all_80_categories` proves it parses.
                ScaleDb::from_toml_str(SHIPPED_TOML, SHIPPED_ORIGIN)
                    .unwrap_or_else(|e| panic!("the shipped scale database is invalid: {e}"))
            })
            .clone()
    }

    /// Parses and validates a database; `origin` (usually the file name) is named in every
    /// error and kept as [`ScaleDb::origin`].
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ScaleDb, ScaleError> {
        if text.len() as u64 > ardet_core::limits::MAX_CONFIG_FILE_BYTES {
            return Err(ScaleError::Toml {
                origin: origin.to_owned(),
                message: format!(
                    "{} bytes: a scale database is at most {} bytes \
                     (ardet_core::limits::MAX_CONFIG_FILE_BYTES)",
                    text.len(),
                    ardet_core::limits::MAX_CONFIG_FILE_BYTES
                ),
            });
        }
        let raw: RawDb = toml::from_str(text).map_err(|e| ScaleError::Toml {
            origin: origin.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        if raw.category.is_empty() {
            return Err(ScaleError::Empty {
                origin: origin.to_owned(),
            });
        }
        let mut table = ScaleTable::new();
        let mut first: [Option<EntryRef>; Category::COUNT] = std::array::from_fn(|_| None);
        for (index, spanned) in raw.category.iter().enumerate() {
            let line = line_of(text, spanned.span().start);
            let (category, range, entry) = parse_entry(origin, index, line, spanned.get_ref())?;
            if let Some(first) = &first[category.index()] {
                return Err(ScaleError::Duplicate {
                    origin: origin.to_owned(),
                    entry,
                    first: first.clone(),
                    category,
                });
            }
            first[category.index()] = Some(entry);
            table.insert(category, range);
        }
        Ok(ScaleDb {
            table,
            origin: origin.to_owned(),
        })
    }

    /// Reads and validates a database file; errors name the file.
    pub fn from_toml_file(path: &Path) -> Result<ScaleDb, ScaleError> {
        // Size checked before reading: the shipped database is 20 KB, and the TOML parser's
        // tables take ~200x their text in memory.
        let text =
            ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_CONFIG_FILE_BYTES)
                .map_err(|source| ScaleError::Io {
                    path: path.to_owned(),
                    source,
                })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// A database from an already validated table (e.g. built in code); `origin` names it in
    /// lookup errors.
    pub fn from_table(table: ScaleTable, origin: &str) -> ScaleDb {
        ScaleDb {
            table,
            origin: origin.to_owned(),
        }
    }

    /// The ranges, indexed by category in O(1) (what the semantic map takes its
    /// `minScale(l)` / `maxScale(l)` from).
    pub fn table(&self) -> &ScaleTable {
        &self.table
    }

    /// The table, by value.
    pub fn into_table(self) -> ScaleTable {
        self.table
    }

    /// Where the database came from: the file, [`SHIPPED_ORIGIN`], or what the caller named.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The range of `label`, or [`ScaleError::NotInDatabase`] naming the category and the
    /// database.
    #[inline]
    pub fn range(&self, label: Category) -> Result<&ScaleRange, ScaleError> {
        self.table
            .get(label)
            .ok_or_else(|| ScaleError::NotInDatabase {
                category: label,
                origin: self.origin.clone(),
            })
    }
}

impl Default for ScaleDb {
    /// The shipped database.
    fn default() -> Self {
        Self::shipped()
    }
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Human-readable type of a TOML value, for [`ScaleError::WrongType`].
fn describe(value: &Value) -> String {
    match value {
        Value::Array(a) => format!("an array of {} value(s)", a.len()),
        other => format!("a {} ({other})", other.type_str()),
    }
}

/// The `[[category]]` fields this format knows.
const KNOWN_FIELDS: [&str; 4] = ["name", "id", "width", "height"];

/// Validates one `[[category]]` table.
fn parse_entry(
    origin: &str,
    index: usize,
    line: usize,
    table: &Table,
) -> Result<(Category, ScaleRange, EntryRef), ScaleError> {
    let name = table.get("name");
    let id = table.get("id");
    let key = match (name, id) {
        (Some(Value::String(s)), _) => Some(format!("{s:?}")),
        (_, Some(Value::Integer(i))) => Some(format!("id = {i}")),
        _ => None,
    };
    let entry = EntryRef { index, key, line };
    let origin_owned = || origin.to_owned();

    // `toml::Table` iterates its keys sorted (in file order if some crate turns on toml's
    // `preserve_order`): the unknown field reported first is deterministic either way.
    if let Some(field) = table.keys().find(|k| !KNOWN_FIELDS.contains(&k.as_str())) {
        return Err(ScaleError::UnknownField {
            origin: origin_owned(),
            entry,
            field: field.clone(),
        });
    }

    let category = match (name, id) {
        (Some(_), Some(_)) => {
            return Err(ScaleError::NameAndId {
                origin: origin_owned(),
                entry,
            });
        }
        (None, None) => {
            return Err(ScaleError::MissingField {
                origin: origin_owned(),
                entry,
                field: "name or id",
            });
        }
        (Some(Value::String(s)), None) => match Category::from_name(s) {
            Ok(c) => c,
            Err(_) => {
                return Err(ScaleError::UnknownCategory {
                    origin: origin_owned(),
                    entry,
                    what: format!("name {s:?}"),
                });
            }
        },
        (Some(other), None) => {
            return Err(ScaleError::WrongType {
                origin: origin_owned(),
                found: describe(other),
                entry,
                field: "name",
                expected: "a COCO category name (a string)",
            });
        }
        (None, Some(Value::Integer(i))) => {
            match u32::try_from(*i).ok().and_then(Category::from_coco_id) {
                Some(c) => c,
                None => {
                    return Err(ScaleError::UnknownCategory {
                        origin: origin_owned(),
                        entry,
                        what: format!("id {i}"),
                    });
                }
            }
        }
        (None, Some(other)) => {
            return Err(ScaleError::WrongType {
                origin: origin_owned(),
                found: describe(other),
                entry,
                field: "id",
                expected: "an official COCO category id (an integer)",
            });
        }
    };

    let width_m = parse_bounds(origin, &entry, table, Axis::Width)?;
    let height_m = parse_bounds(origin, &entry, table, Axis::Height)?;
    Ok((category, ScaleRange { width_m, height_m }, entry))
}

#[derive(Clone, Copy)]
enum Axis {
    Width,
    Height,
}

impl Axis {
    fn field(self) -> &'static str {
        match self {
            Axis::Width => "width",
            Axis::Height => "height",
        }
    }

    fn bound(self, i: usize) -> &'static str {
        match (self, i) {
            (Axis::Width, 0) => "width[0]",
            (Axis::Width, _) => "width[1]",
            (Axis::Height, 0) => "height[0]",
            (Axis::Height, _) => "height[1]",
        }
    }
}

/// Reads and validates `width`/`height = [min, max]`: two finite, non-negative numbers with
/// `min ≤ max ≤` [`ardet_core::limits::MAX_OBJECT_SIZE_M`].
fn parse_bounds(
    origin: &str,
    entry: &EntryRef,
    table: &Table,
    axis: Axis,
) -> Result<[f64; 2], ScaleError> {
    let field = axis.field();
    let value = table.get(field).ok_or_else(|| ScaleError::MissingField {
        origin: origin.to_owned(),
        entry: entry.clone(),
        field,
    })?;
    let wrong_type = || ScaleError::WrongType {
        origin: origin.to_owned(),
        entry: entry.clone(),
        field,
        expected: "an array of two numbers [min, max] in metres",
        found: describe(value),
    };
    let Value::Array(items) = value else {
        return Err(wrong_type());
    };
    let [lo, hi] = items.as_slice() else {
        return Err(wrong_type());
    };
    let mut bounds = [0.0; 2];
    for (i, (item, slot)) in [lo, hi].into_iter().zip(&mut bounds).enumerate() {
        let v = match item {
            Value::Float(f) => *f,
            // Metre bounds are far below 2^53: the conversion is exact.
            Value::Integer(n) => *n as f64,
            _ => return Err(wrong_type()),
        };
        if !v.is_finite() {
            return Err(ScaleError::NonFinite {
                origin: origin.to_owned(),
                entry: entry.clone(),
                field: axis.bound(i),
                value: v,
            });
        }
        if v < 0.0 {
            return Err(ScaleError::Negative {
                origin: origin.to_owned(),
                entry: entry.clone(),
                field: axis.bound(i),
                value: v,
            });
        }
        if v > ardet_core::limits::MAX_OBJECT_SIZE_M {
            return Err(ScaleError::TooLarge {
                origin: origin.to_owned(),
                entry: entry.clone(),
                field: axis.bound(i),
                value: v,
            });
        }
        *slot = v;
    }
    if bounds[0] > bounds[1] {
        return Err(ScaleError::MinAboveMax {
            origin: origin.to_owned(),
            entry: entry.clone(),
            field,
            min: bounds[0],
            max: bounds[1],
        });
    }
    Ok(bounds)
}

#[cfg(test)]
mod tests;
