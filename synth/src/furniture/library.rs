//! [`FurnitureLibrary`]: the models rooms are furnished from — the shipped catalogue, a folder
//! of OBJ files, or a textured asset library.

use std::path::Path;
use std::sync::Arc;

use ardet_core::Category;

use super::{CATALOG, FurnitureModel, loader};
use crate::assets::AssetLibrary;
use crate::error::Result;

/// A set of furniture models.
#[derive(Debug, Clone, Default)]
pub struct FurnitureLibrary {
    /// The models, in manifest (or sorted file-name) order.
    pub models: Vec<FurnitureModel>,
    /// A textured asset library ([`crate::assets`]): when set, rooms are typed rooms built
    /// from it (the typed-room layout (`layout`)) and `models` holds its models' furniture entries.
    pub assets: Option<Arc<AssetLibrary>>,
}

impl FurnitureLibrary {
    /// The shipped catalogue built in memory (the same geometry as the fixture files, without
    /// the OBJ round trip).
    pub fn builtin() -> Self {
        FurnitureLibrary {
            models: CATALOG
                .iter()
                .map(|e| FurnitureModel {
                    name: e.stem.to_owned(),
                    category: e.coco_category(),
                    placement: e.placement,
                    support: e.support,
                    mesh: Arc::new(e.mesh()),
                    size: e.size(),
                })
                .collect(),
            assets: None,
        }
    }

    /// Loads a folder of OBJ files through `tobj`. With a `manifest.toml`, exactly the files it
    /// lists; without, every `*.obj` (sorted by name) with its category from the file stem
    /// (`dining_table_2.obj` → "dining table": trailing digits dropped, `_` and `-` as spaces;
    /// a stem that is no COCO name is clutter).
    pub fn load_dir(dir: &Path) -> Result<Self> {
        loader::load_dir(dir)
    }

    /// A library of textured assets ([`crate::assets::AssetLibrary::load`]) for typed rooms.
    pub fn from_assets(assets: AssetLibrary) -> Self {
        FurnitureLibrary {
            models: assets.models.iter().map(|m| m.furniture.clone()).collect(),
            assets: Some(Arc::new(assets)),
        }
    }

    /// The distinct COCO categories in the library, sorted by COCO id.
    pub fn categories(&self) -> Vec<Category> {
        let mut c: Vec<Category> = self.models.iter().filter_map(|m| m.category).collect();
        c.sort_by_key(|c| c.coco_id());
        c.dedup();
        c
    }
}
