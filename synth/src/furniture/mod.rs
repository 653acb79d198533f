//! The furniture catalogue: the project's own meshes for 22 COCO indoor categories (plus a
//! non-COCO counter that holds small objects), their real-world size distributions, the
//! fixture writer (`ardet synth furniture --out fixtures/furniture`), and the library loader
//! for any OBJ folder (with a manifest, or with categories taken from file names).
//!
//! Every shipped mesh is authored in its object frame: metres, +Y up, footprint centred at
//! `x = z = 0`, lowest point at `y = 0`, front facing +Z (a chair's back is at −Z). A placed
//! instance is the mesh scaled per axis to a size drawn from its category's distribution.

// The parts: `catalogue` (the shipped set as data), `builders` (its procedural meshes),
// `loader` (reading a furniture folder: manifest, OBJ through tobj, validation).
mod builders;
mod catalogue;
mod library;
mod loader;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ardet_core::Category;
use serde::{Deserialize, Serialize};

pub use catalogue::{CATALOG, CatalogEntry};
pub use library::FurnitureLibrary;
pub use loader::{MANIFEST_VERSION, Manifest, ManifestEntry, category_from_stem};

use crate::error::{Result, SynthError, io_err};
use crate::mesh::{Mesh, ObjImport};

/// Where an object goes in a room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Stands on the floor, anywhere.
    Floor,
    /// Stands on the floor with its back (−Z) against a wall.
    Wall,
    /// Stands on a support surface (a table or counter top).
    OnSupport,
}

/// A real-world size distribution: independent normals per axis, truncated at ±2 sd.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizeDistribution {
    /// Mean `[width (x), depth (z), height (y)]`, metres.
    pub mean_m: [f64; 3],
    /// Standard deviation per axis, metres.
    pub sd_m: [f64; 3],
    /// Where the numbers come from.
    pub source: String,
}

/// One usable furniture model.
#[derive(Debug, Clone)]
pub struct FurnitureModel {
    /// Name (file stem).
    pub name: String,
    /// COCO category, `None` for clutter.
    pub category: Option<Category>,
    /// Placement role.
    pub placement: Placement,
    /// Whether small objects may stand on it.
    pub support: bool,
    /// The mesh, normalised and grounded.
    pub mesh: Arc<Mesh>,
    /// Real-world sizes.
    pub size: SizeDistribution,
}

/// The shipped fixture folder, `fixtures/furniture/` of this repository.
pub fn fixture_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/furniture"
    ))
}

/// Writes every catalogue mesh as `<stem>.obj` plus `manifest.toml` into `dir` (created if
/// needed). Returns the written paths. The output is deterministic.
pub fn write_fixtures(dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut written = Vec::new();
    let mut manifest = Manifest {
        version: MANIFEST_VERSION,
        meshes: Vec::new(),
    };
    for e in CATALOG {
        let file = format!("{}.obj", e.stem);
        let path = dir.join(&file);
        std::fs::write(&path, e.mesh().to_obj(e.stem)).map_err(io_err(&path))?;
        written.push(path);
        manifest.meshes.push(ManifestEntry {
            file,
            category: e.category.map(str::to_owned),
            placement: Some(e.placement),
            support: Some(e.support),
            import: ObjImport::default(),
            size: Some(e.size()),
        });
    }
    let path = dir.join("manifest.toml");
    let text = toml::to_string(&manifest).map_err(|e| SynthError::Manifest {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    let header = "# ardet-synth furniture: written by `ardet synth furniture --out <dir>`.\n\
                  # Sizes are [width (x), depth (z), height (y)] in metres, normal, truncated at ±2 sd.\n";
    std::fs::write(&path, format!("{header}{text}")).map_err(io_err(&path))?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_fixtures_are_current_and_load_through_tobj() {
        let dir = fixture_dir();
        let lib = FurnitureLibrary::load_dir(&dir).unwrap();
        assert_eq!(lib.models.len(), CATALOG.len());
        let builtin = FurnitureLibrary::builtin();
        for (a, b) in lib.models.iter().zip(&builtin.models) {
            assert_eq!(a.category, b.category);
            assert_eq!(a.mesh.n_triangles(), b.mesh.n_triangles(), "{}", a.name);
            let (sa, sb) = (a.mesh.size(), b.mesh.size());
            for i in 0..3 {
                assert!((sa[i] - sb[i]).abs() < 2e-4, "{}: {sa:?} vs {sb:?}", a.name);
            }
        }
        // The committed files are what the generator writes now.
        let tmp = tempfile::tempdir().unwrap();
        for path in write_fixtures(tmp.path()).unwrap() {
            let name = path.file_name().unwrap();
            let committed = std::fs::read(dir.join(name)).unwrap();
            assert_eq!(
                std::fs::read(&path).unwrap(),
                committed,
                "{name:?} is stale: rerun `ardet synth furniture`"
            );
        }
        let total: u64 = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len())
            .sum();
        assert!(total < 1 << 20, "fixtures are {total} bytes");
    }
}
