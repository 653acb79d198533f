//! Loading a furniture folder ([`FurnitureLibrary::load_dir`]): its `manifest.toml`
//! ([`Manifest`]) or, without one, categories from the file names ([`category_from_stem`]);
//! every mesh read through `tobj` ([`Mesh::load_obj`]) and each entry validated (a file inside
//! the folder, a known category, sizes with mean > 2 sd ≥ 0), errors naming the manifest.

use std::path::Path;
use std::sync::Arc;

use ardet_core::Category;
use serde::{Deserialize, Serialize};

use super::{CATALOG, FurnitureLibrary, FurnitureModel, Placement, SizeDistribution};
use crate::error::{Result, SynthError, io_err};
use crate::mesh::{Mesh, ObjImport};

/// The manifest of a furniture folder (`manifest.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Manifest format version ([`MANIFEST_VERSION`]).
    pub version: u32,
    /// One entry per mesh file.
    #[serde(rename = "mesh")]
    pub meshes: Vec<ManifestEntry>,
}

/// Current manifest version.
pub const MANIFEST_VERSION: u32 = 1;

/// One mesh file of a manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// File name relative to the manifest's folder, inside it (`..` and absolute paths are
    /// refused; a symbolic link placed in the folder may point anywhere).
    pub file: String,
    /// COCO category name or id; absent for clutter (placed and rendered, never ground truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category: Option<String>,
    /// Placement role (default: from the category's built-in entry, else `floor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<Placement>,
    /// Whether small objects may stand on it (default: from the built-in entry, else false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<bool>,
    /// Units and up axis of the file (per-file override).
    #[serde(default, skip_serializing_if = "is_default_import")]
    pub import: ObjImport,
    /// Real-world size distribution (default: the built-in one of its category, else the
    /// mesh's own normalised size with a 5 % spread).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<SizeDistribution>,
}

fn is_default_import(i: &ObjImport) -> bool {
    *i == ObjImport::default()
}

/// The work of [`FurnitureLibrary::load_dir`] (documented there).
pub(super) fn load_dir(dir: &Path) -> Result<FurnitureLibrary> {
    let manifest_path = dir.join("manifest.toml");
    let manifest = if manifest_path.exists() {
        let text = ardet_core::limits::read_text_file(
            &manifest_path,
            ardet_core::limits::MAX_CONFIG_FILE_BYTES,
        )
        .map_err(io_err(&manifest_path))?;
        let m: Manifest = toml::from_str(&text).map_err(|e| SynthError::Manifest {
            path: manifest_path.clone(),
            reason: e.to_string(),
        })?;
        if m.version != MANIFEST_VERSION {
            return Err(SynthError::Manifest {
                path: manifest_path,
                reason: format!("version {} (supported: {MANIFEST_VERSION})", m.version),
            });
        }
        m
    } else {
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .map_err(io_err(dir))?
            .filter_map(|e| e.ok())
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| n.to_ascii_lowercase().ends_with(".obj"))
            .collect();
        files.sort();
        Manifest {
            version: MANIFEST_VERSION,
            meshes: files
                .into_iter()
                .map(|file| ManifestEntry {
                    category: category_from_stem(&file).map(|c| c.name().to_owned()),
                    file,
                    placement: None,
                    support: None,
                    import: ObjImport::default(),
                    size: None,
                })
                .collect(),
        }
    };
    let mut models = Vec::with_capacity(manifest.meshes.len());
    for entry in &manifest.meshes {
        models.push(load_entry(dir, &manifest_path, entry)?);
    }
    if models.is_empty() {
        return Err(SynthError::Manifest {
            path: manifest_path,
            reason: format!("no OBJ files in {}", dir.display()),
        });
    }
    Ok(FurnitureLibrary {
        models,
        assets: None,
    })
}

fn load_entry(dir: &Path, manifest_path: &Path, entry: &ManifestEntry) -> Result<FurnitureModel> {
    // The manifest names files of its own folder only (fuzz regression
    // `manifest-absolute-path-dev-zero`: `file = "/dev/zero"` read without end).
    if let Some(why) = ardet_session::unsafe_relative_path(&entry.file) {
        return Err(SynthError::Manifest {
            path: manifest_path.to_path_buf(),
            reason: format!(
                "file {:?}: {why} (a manifest names files inside its own folder)",
                entry.file
            ),
        });
    }
    let path = dir.join(&entry.file);
    let category = match &entry.category {
        None => None,
        Some(c) => Some(c.parse::<Category>().map_err(|e| SynthError::Manifest {
            path: manifest_path.to_path_buf(),
            reason: format!("{}: category {c:?}: {e}", entry.file),
        })?),
    };
    let builtin = category.and_then(|c| CATALOG.iter().find(|e| e.coco_category() == Some(c)));
    let mesh = Mesh::load_obj(&path, entry.import)?;
    let size = match (&entry.size, builtin) {
        (Some(s), _) => s.clone(),
        (None, Some(b)) => b.size(),
        (None, None) => {
            let s = mesh.size();
            let mean = [s[0], s[2], s[1]];
            SizeDistribution {
                mean_m: mean,
                sd_m: mean.map(|x| 0.05 * x),
                source: "the mesh's own normalised size, 5 % spread (no category size known)"
                    .into(),
            }
        }
    };
    for (axis, (m, sd)) in ["width", "depth", "height"]
        .iter()
        .zip(size.mean_m.iter().zip(size.sd_m.iter()))
    {
        if !(m.is_finite() && *m > 0.0 && sd.is_finite() && *sd >= 0.0 && 2.0 * sd < *m) {
            return Err(SynthError::Manifest {
                path: manifest_path.to_path_buf(),
                reason: format!(
                    "{}: size {axis}: mean {m} m, sd {sd} m (need mean > 2 sd ≥ 0)",
                    entry.file
                ),
            });
        }
    }
    Ok(FurnitureModel {
        name: Path::new(&entry.file)
            .file_stem()
            .map_or_else(|| entry.file.clone(), |s| s.to_string_lossy().into_owned()),
        category,
        placement: entry.placement.or(builtin.map(|b| b.placement)).unwrap_or(
            if size.mean_m[2] < 0.4 {
                Placement::OnSupport
            } else {
                Placement::Floor
            },
        ),
        support: entry
            .support
            .or(builtin.map(|b| b.support))
            .unwrap_or(false),
        mesh: Arc::new(mesh),
        size,
    })
}

/// The COCO category named by a file stem, if any (see [`FurnitureLibrary::load_dir`]).
pub fn category_from_stem(file: &str) -> Option<Category> {
    let stem = Path::new(file)
        .file_stem()?
        .to_string_lossy()
        .to_ascii_lowercase();
    let name: String = stem.replace(['_', '-'], " ");
    let name = name.trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ');
    Category::from_name(name).ok()
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::mesh::UpAxis;

    #[test]
    fn category_from_file_names() {
        assert_eq!(
            category_from_stem("dining_table_2.obj"),
            Category::from_name("dining table").ok()
        );
        assert_eq!(
            category_from_stem("Chair.obj"),
            Category::from_name("chair").ok()
        );
        assert_eq!(
            category_from_stem("potted-plant.obj"),
            Category::from_name("potted plant").ok()
        );
        assert_eq!(category_from_stem("bookshelf.obj"), None);
    }

    #[test]
    fn folder_without_manifest_takes_categories_from_names() {
        let tmp = tempfile::tempdir().unwrap();
        let mut m = Mesh::default();
        m.add_box([0.0, 0.0, 0.0], [40.0, 80.0, 40.0]); // centimetres
        std::fs::write(tmp.path().join("chair_3.obj"), m.to_obj("c")).unwrap();
        std::fs::write(tmp.path().join("shelf.obj"), m.to_obj("s")).unwrap();
        let lib = FurnitureLibrary::load_dir(tmp.path()).unwrap();
        assert_eq!(lib.models[0].category, Category::from_name("chair").ok());
        assert_eq!(lib.models[1].category, None);
        assert!((lib.models[1].mesh.size()[1] - 0.8).abs() < 1e-9);
        assert_eq!(lib.models[1].size.mean_m, [0.4, 0.4, 0.8]);
    }

    #[test]
    fn bad_manifest_is_refused_with_the_file() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(
            tmp.path().join("manifest.toml"),
            "version = 1\n[[mesh]]\nfile = \"x.obj\"\ncategory = \"spaceship\"\n",
        )
        .unwrap();
        let e = FurnitureLibrary::load_dir(tmp.path())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("manifest.toml") && e.contains("spaceship"),
            "{e}"
        );
    }

    fn shared_obj_dir() -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/obj"))
    }

    /// The per-file settings of `../shared/obj/` (from its README and a look at the extents):
    /// file, category (None = clutter), up axis.
    const SHARED: &[(&str, Option<&str>, UpAxis)] = &[
        ("polyhaven_cc0/sofa_03.obj", Some("couch"), UpAxis::Y),
        (
            "polyhaven_cc0/wooden_table_02.obj",
            Some("dining table"),
            UpAxis::Y,
        ),
        (
            "polyhaven_cc0/painted_wooden_stool.obj",
            Some("chair"),
            UpAxis::Y,
        ),
        ("polyhaven_cc0/tea_set_01.obj", None, UpAxis::Y),
        ("polyhaven_cc0/painted_wooden_cabinet.obj", None, UpAxis::Y),
        (
            "polyhaven_cc0/painted_wooden_cabinet_02.obj",
            None,
            UpAxis::Y,
        ),
        ("polyhaven_cc0/wooden_bookshelf_worn.obj", None, UpAxis::Y),
        (
            "ycb_ccby/006_mustard_bottle_textured.obj",
            Some("bottle"),
            UpAxis::Z,
        ),
        ("tri_bsd3/evo_bowl_col.obj", Some("bowl"), UpAxis::Z),
        ("pybullet_zlib/mug.obj", Some("cup"), UpAxis::Z),
    ];

    #[test]
    fn every_shared_real_world_obj_loads_or_is_refused_with_a_reason() {
        let dir = shared_obj_dir();
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .flat_map(|d| std::fs::read_dir(d.unwrap().path()).into_iter().flatten())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "obj"))
            .collect();
        files.sort();
        assert_eq!(files.len(), SHARED.len(), "{files:?}");
        let mut report = Vec::new();
        for path in &files {
            let rel = path
                .strip_prefix(&dir)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let (_, _, up) = SHARED
                .iter()
                .find(|(f, _, _)| *f == rel)
                .unwrap_or_else(|| panic!("{rel} has no settings"));
            match Mesh::load_obj(
                path,
                ObjImport {
                    units: crate::mesh::Units::Auto,
                    up: *up,
                },
            ) {
                Ok(m) => {
                    let s = m.size();
                    // Normalised: grounded, +Y up, metres (every file is an indoor object < 3 m).
                    assert!(m.bounds().unwrap().0.y.abs() < 1e-9);
                    assert!(s.iter().all(|x| *x > 0.01 && *x < 3.0), "{rel}: {s:?}");
                    report.push(format!(
                        "loads   {rel}: {} triangles, {:.3} x {:.3} x {:.3} m",
                        m.n_triangles(),
                        s[0],
                        s[1],
                        s[2]
                    ));
                }
                Err(e) => report.push(format!("refused {rel}: {e}")),
            }
        }
        println!("{}", report.join("\n"));
        // The up-axis overrides put the tall side up: the bottle stands, the mug's handle is horizontal.
        let bottle = Mesh::load_obj(
            &dir.join("ycb_ccby/006_mustard_bottle_textured.obj"),
            ObjImport {
                up: UpAxis::Z,
                ..ObjImport::default()
            },
        )
        .unwrap();
        assert!(bottle.size()[1] > 0.18, "{:?}", bottle.size());
        let sofa =
            Mesh::load_obj(&dir.join("polyhaven_cc0/sofa_03.obj"), ObjImport::default()).unwrap();
        assert!((sofa.size()[0] - 2.73).abs() < 0.01);
        assert!(report.iter().all(|l| l.starts_with("loads")), "{report:?}");
    }

    #[test]
    fn shared_real_world_objs_furnish_a_room_through_a_manifest() {
        let dir = shared_obj_dir();
        let tmp = tempfile::tempdir().unwrap();
        let mut manifest = Manifest {
            version: MANIFEST_VERSION,
            meshes: Vec::new(),
        };
        for (file, cat, up) in SHARED {
            // A manifest names files of its own folder: link the shared meshes in.
            let link = tmp.path().join(file);
            std::fs::create_dir_all(link.parent().unwrap()).unwrap();
            std::os::unix::fs::symlink(dir.join(file), link).unwrap();
            manifest.meshes.push(ManifestEntry {
                file: (*file).to_owned(),
                category: cat.map(str::to_owned),
                placement: None,
                support: None,
                import: ObjImport {
                    units: crate::mesh::Units::Metres,
                    up: *up,
                },
                size: None,
            });
        }
        std::fs::write(
            tmp.path().join("manifest.toml"),
            toml::to_string(&manifest).unwrap(),
        )
        .unwrap();
        let lib = FurnitureLibrary::load_dir(tmp.path()).unwrap();
        assert_eq!(lib.models.len(), SHARED.len());
        // Unknown-category meshes keep their own size; known ones use the category's sizes.
        let shelf = lib
            .models
            .iter()
            .find(|m| m.name == "wooden_bookshelf_worn")
            .unwrap();
        assert!(
            (shelf.size.mean_m[2] - 2.063).abs() < 0.01,
            "{:?}",
            shelf.size.mean_m
        );
        let room =
            crate::room::Room::generate(4, &lib, &crate::room::RoomConfig::default()).unwrap();
        assert!(room.objects.len() >= 3);
    }
}
