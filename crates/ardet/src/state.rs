//! A session's saved state: the semantic map and the object stage in one file (spec §5.5.6).
//!
//! The file is the map's (`ARDETMAP`, versioned, CRC-checked, written atomically: temporary
//! file, `fsync`, rename, folder `fsync`); the object stage's state is its `OBJECTS1` section
//! ([`ardet_objects::SECTION_TAG`]). A map file of version 1 (no sections) loads as a map
//! without objects.
//!
//! ```
//! use ardet::map::{MapConfig, OnlineSemanticMap};
//! use ardet::objects::{ObjectConfig, ObjectTracker};
//! use ardet::scale::ScaleDb;
//! use ardet::state::{load_state, save_state};
//!
//! let db = ScaleDb::shipped();
//! let map = OnlineSemanticMap::new(MapConfig::with_scales(db.table().clone()))?;
//! let objects = ObjectTracker::new(ObjectConfig::with_scales(db.table().clone()))?;
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("room.ardetmap");
//! save_state(&path, &map, Some(&objects))?;
//! let (map2, objects2) = load_state(&path)?;
//! assert_eq!(map2, map);
//! assert_eq!(objects2, Some(objects));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use ardet_map::{MapError, MapSection, OnlineSemanticMap};
use ardet_objects::{ObjectError, ObjectTracker, SECTION_TAG};

/// Errors saving or loading a state file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// The map file itself (I/O, format, checksum, version), naming the file.
    #[error(transparent)]
    Map(#[from] MapError),
    /// The object section does not decode.
    #[error("{}: object section {}: {source}", path.display(), String::from_utf8_lossy(&SECTION_TAG))]
    Objects {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: ObjectError,
    },
    /// A section this build does not know: refused rather than dropped on the next save.
    #[error("{}: unknown section {tag:?}; this build reads only {:?}", path.display(), String::from_utf8_lossy(&SECTION_TAG))]
    UnknownSection {
        /// The file.
        path: PathBuf,
        /// The tag, as text.
        tag: String,
    },
}

/// Saves `map` and (when given) the object stage to `path`, atomically: a crash at any moment
/// leaves the previous file or the new one, whole.
pub fn save_state(
    path: impl AsRef<Path>,
    map: &OnlineSemanticMap,
    objects: Option<&ObjectTracker>,
) -> Result<(), StateError> {
    let sections: Vec<MapSection> = objects
        .map(|o| MapSection::new(SECTION_TAG, o.to_bytes()))
        .into_iter()
        .collect();
    Ok(map.save_to_path_with_sections(path, &sections)?)
}

/// Loads what [`save_state`] wrote; the objects are `None` when the file has no object
/// section (a map saved alone, or a version-1 map file).
pub fn load_state(
    path: impl AsRef<Path>,
) -> Result<(OnlineSemanticMap, Option<ObjectTracker>), StateError> {
    let path = path.as_ref();
    let (map, sections) = OnlineSemanticMap::load_from_path_with_sections(path)?;
    let mut objects = None;
    for s in sections {
        if s.tag != SECTION_TAG {
            return Err(StateError::UnknownSection {
                path: path.to_owned(),
                tag: String::from_utf8_lossy(&s.tag).into_owned(),
            });
        }
        objects =
            Some(
                ObjectTracker::from_bytes(&s.bytes).map_err(|source| StateError::Objects {
                    path: path.to_owned(),
                    source,
                })?,
            );
    }
    Ok((map, objects))
}
