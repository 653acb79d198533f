//! The textured asset library (`../shared/assets`, or any folder of the same layout): metric
//! textured OBJ models of COCO categories with their licences and attribution, and floor and
//! wall textures. the typed-room layout (`layout`) builds typed rooms from it.
//!
//! Layout of a library folder:
//! - `index.json` (optional): every model's category, `obj` path, licence, attribution,
//!   source, declared size and texture sizes, and the detector check's scores (`yolox_best`,
//!   `yolo11_best`, per-view scores); `textures` lists the floor/wall textures with licence,
//!   attribution and whether they tile seamlessly;
//! - without `index.json`: `models/<category>/<model>/model.obj` (category folder names use
//!   `_` for spaces: `dining_table`), and every PNG/JPEG in `textures/` (licence and
//!   attribution then unknown);
//! - `textures/floor_*` are floor textures, `textures/wall_*` wall textures (the library's
//!   naming; index.json's file names follow it).
//!
//! Models are metric, +Y up, base at `y = 0` ([`Mesh::load_obj_textured`] with
//! [`Units::Metres`]). Each model is turned about +Y so that its **front faces +Z**, the
//! convention of [`crate::furniture`] (the sources' yaw is not normalised); the turn is a
//! quarter-turn multiple chosen, in this order:
//! 1. tables and benches have no front: a quarter turn when deeper than wide, so the long side
//!    runs along x;
//! 2. seats, beds and toilets (chair, couch, bed, toilet): the backrest, headboard or cistern
//!    is the back — the area-weighted centroid of the triangles in the top 30 % of the
//!    height, offset from the footprint centre by more than 10 % of the half-extent, marks
//!    the back side;
//! 3. otherwise, the detector check's views (index.json): the cardinal direction (view
//!    azimuth 0° = seen from +Z, 90° = from +X, …) whose score (YOLOX + YOLO11 at that view,
//!    plus half of the two neighbouring diagonal views) beats the source kit's convention by
//!    0.3 or more, its own view scoring at least 0.4 — a TV's screen, an oven's door are
//!    what a detector recognises;
//! 4. else the kit's convention: Kenney models face −Z, all others +Z.
//!
//! Recognisability: the README's detector check says which models neither detector
//! recognises (best < 0.5 for both). They still load; [`AssetModel::weight`] makes room
//! building prefer the recognisable ones: weight = 0.1 + max(yolox_best, yolo11_best), so a
//! model scored 0.9 is drawn 10× as often as one scored 0 (which still appears: the data set
//! keeps hard cases). Without scores a model weighs 0.6.
//!
//! Attribution: every model and texture keeps its licence and attribution string
//! ([`AssetLibrary::attributions`]); renders made from these assets must show them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ardet_core::Category;
use serde::Deserialize;

use crate::error::{Result, SynthError, io_err};
use crate::furniture::{CATALOG, FurnitureModel, Placement, SizeDistribution};
use crate::material::Texture;
use crate::mesh::{Mesh, ObjImport, Units, UpAxis};
use crate::obj_textured::TextureCache;

/// Relative size spread of an asset instance (the file is metric: instances vary by ±2 sd =
/// ±6 %, as real pieces of one model do not, but copies of one model should not all match).
pub const ASSET_SIZE_SD: f64 = 0.03;

/// The detector check's scores of one model (index.json).
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorScores {
    /// Best score of the target class over the views, YOLOX-Nano.
    pub yolox_best: f64,
    /// Best score of the target class over the views, YOLO11n.
    pub yolo11_best: f64,
    /// Per view: `(azimuth°, elevation°, yolox, yolo11)`; azimuth 0° looks from +Z, 90° from
    /// +X.
    pub views: Vec<(f64, f64, f64, f64)>,
}

impl DetectorScores {
    /// `max(yolox_best, yolo11_best)`.
    pub fn best(&self) -> f64 {
        self.yolox_best.max(self.yolo11_best)
    }
}

/// One model of the library.
#[derive(Debug, Clone)]
pub struct AssetModel {
    /// The model's name (its folder name, e.g. `aws_chair_a`).
    pub name: String,
    /// COCO category.
    pub category: Category,
    /// The OBJ file.
    pub obj: PathBuf,
    /// As placed by the room builder: the textured mesh turned front-to-+Z and grounded, the
    /// file's metric size with a [`ASSET_SIZE_SD`] spread, placement and support role from
    /// the category's built-in entry.
    pub furniture: FurnitureModel,
    /// The turn about +Y applied to the file's mesh (see the module docs), radians.
    pub front_yaw_rad: f64,
    /// The file's size `[x, y, z]` before the turn, metres.
    pub file_size_m: [f64; 3],
    /// index.json's declared size `[W, H, D]` (x, y, z), metres.
    pub declared_size_m: Option<[f64; 3]>,
    /// index.json's declared texture sizes (`"1024x1024"`), one per texture file.
    pub declared_textures: Vec<String>,
    /// Licence (SPDX-like, e.g. `CC0-1.0`).
    pub licence: String,
    /// Attribution line.
    pub attribution: String,
    /// Source repository, commit and path.
    pub source: String,
    /// The detector check's scores, when index.json has them.
    pub scores: Option<DetectorScores>,
}

impl AssetModel {
    /// Whether either detector recognised it in the check (best ≥ 0.5); `true` when unknown.
    pub fn recognised(&self) -> bool {
        self.scores.as_ref().is_none_or(|s| s.best() >= 0.5)
    }

    /// Sampling weight for room building: `0.1 + max(yolox_best, yolo11_best)`, 0.6 when
    /// unscored.
    pub fn weight(&self) -> f64 {
        0.1 + self.scores.as_ref().map_or(0.5, DetectorScores::best)
    }
}

/// Floor or wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceKind {
    /// A floor texture (`textures/floor_*`).
    Floor,
    /// A wall texture (`textures/wall_*`).
    Wall,
}

/// A floor or wall texture.
#[derive(Debug, Clone)]
pub struct SurfaceTexture {
    /// File name stem (`floor_wood_rosewood`).
    pub name: String,
    /// Floor or wall.
    pub kind: SurfaceKind,
    /// The decoded texture.
    pub texture: Arc<Texture>,
    /// One repeat of the texture, `[along u, along v]`, metres: 1 m across (1.2 m for the
    /// ceramic tiles, whose image holds 4 × 4 tiles of 30 cm), the other side keeping the
    /// image's aspect ratio.
    pub tile_m: [f64; 2],
    /// Whether it tiles without a visible seam (index.json `tileable`; `true` when unknown).
    pub tileable: bool,
    /// Licence.
    pub licence: String,
    /// Attribution line.
    pub attribution: String,
}

/// The loaded library.
#[derive(Debug, Clone, Default)]
pub struct AssetLibrary {
    /// The library folder.
    pub dir: PathBuf,
    /// Models, in index.json order (or sorted by category folder, then model folder).
    pub models: Vec<AssetModel>,
    /// Floor textures.
    pub floors: Vec<SurfaceTexture>,
    /// Wall textures.
    pub walls: Vec<SurfaceTexture>,
}

#[derive(Debug, Deserialize)]
struct IndexFile {
    models: Vec<IndexModel>,
    #[serde(default)]
    textures: Vec<IndexTexture>,
}

#[derive(Debug, Deserialize)]
struct IndexModel {
    category: String,
    #[serde(default)]
    coco_name: Option<String>,
    name: String,
    obj: String,
    #[serde(default)]
    licence: String,
    #[serde(default)]
    attribution: String,
    #[serde(default)]
    source_repo: String,
    #[serde(default)]
    source_commit: String,
    #[serde(default)]
    source_path: String,
    #[serde(default)]
    size_m_whd: Option<[f64; 3]>,
    #[serde(default)]
    textures: Vec<String>,
    #[serde(default)]
    yolox_best: Option<f64>,
    #[serde(default)]
    yolo11_best: Option<f64>,
    #[serde(default)]
    views: Vec<IndexView>,
}

#[derive(Debug, Deserialize)]
struct IndexView {
    az: f64,
    el: f64,
    #[serde(default)]
    yolox: f64,
    #[serde(default)]
    yolo11: f64,
}

#[derive(Debug, Deserialize)]
struct IndexTexture {
    file: String,
    #[serde(default)]
    licence: String,
    #[serde(default)]
    attribution: String,
    #[serde(default)]
    tileable: Option<bool>,
}

/// A path from index.json: relative, no `..`, inside `dir`.
fn inside(dir: &Path, index: &Path, rel: &str) -> Result<PathBuf> {
    let p = Path::new(rel);
    if rel.is_empty()
        || p.components()
            .any(|c| !matches!(c, std::path::Component::Normal(_)))
    {
        return Err(SynthError::Manifest {
            path: index.to_path_buf(),
            reason: format!("{rel:?}: need a relative path inside the library (no `..`)"),
        });
    }
    Ok(dir.join(p))
}

impl AssetLibrary {
    /// Loads a library folder (see the [module docs](self)): every model (textured mesh,
    /// front turned to +Z), every floor and wall texture. Fails on the first unusable file,
    /// naming it.
    pub fn load(dir: &Path) -> Result<AssetLibrary> {
        if !dir.is_dir() {
            return Err(SynthError::Io {
                path: dir.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "asset library folder not found",
                ),
            });
        }
        let index_path = dir.join("index.json");
        let index: Option<IndexFile> = if index_path.exists() {
            let text = ardet_core::limits::read_text_file(
                &index_path,
                ardet_core::limits::MAX_TEXT_FILE_BYTES,
            )
            .map_err(io_err(&index_path))?;
            Some(
                serde_json::from_str(&text).map_err(|e| SynthError::Manifest {
                    path: index_path.clone(),
                    reason: e.to_string(),
                })?,
            )
        } else {
            None
        };
        let mut cache = TextureCache::default();
        let mut models = Vec::new();
        let mut texture_entries: Vec<(PathBuf, String, String, Option<bool>)> = Vec::new();
        match &index {
            Some(index) => {
                for m in &index.models {
                    let name = m
                        .coco_name
                        .clone()
                        .unwrap_or_else(|| m.category.replace('_', " "));
                    let category =
                        Category::from_name(&name).map_err(|e| SynthError::Manifest {
                            path: index_path.clone(),
                            reason: format!("model {}: category {name:?}: {e}", m.name),
                        })?;
                    let obj = inside(dir, &index_path, &m.obj)?;
                    let scores = match (m.yolox_best, m.yolo11_best) {
                        (Some(x), Some(y)) => Some(DetectorScores {
                            yolox_best: x,
                            yolo11_best: y,
                            views: m
                                .views
                                .iter()
                                .map(|v| (v.az, v.el, v.yolox, v.yolo11))
                                .collect(),
                        }),
                        _ => None,
                    };
                    let source = if m.source_repo.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "{} @ {} : {}",
                            m.source_repo, m.source_commit, m.source_path
                        )
                    };
                    models.push(load_model(
                        &m.name,
                        category,
                        &obj,
                        scores,
                        [m.licence.clone(), m.attribution.clone(), source],
                        m.size_m_whd,
                        m.textures.clone(),
                        &mut cache,
                    )?);
                }
                for t in &index.textures {
                    texture_entries.push((
                        inside(dir, &index_path, &t.file)?,
                        t.licence.clone(),
                        t.attribution.clone(),
                        t.tileable,
                    ));
                }
            }
            None => {
                let models_dir = dir.join("models");
                for cat_dir in sorted_dirs(&models_dir)? {
                    let folder = file_name(&cat_dir);
                    let name = folder.replace('_', " ");
                    let category =
                        Category::from_name(&name).map_err(|e| SynthError::Manifest {
                            path: cat_dir.clone(),
                            reason: format!("category folder {folder:?}: {e}"),
                        })?;
                    for model_dir in sorted_dirs(&cat_dir)? {
                        let obj = model_dir.join("model.obj");
                        if !obj.exists() {
                            continue;
                        }
                        models.push(load_model(
                            &file_name(&model_dir),
                            category,
                            &obj,
                            None,
                            [String::new(), String::new(), String::new()],
                            None,
                            Vec::new(),
                            &mut cache,
                        )?);
                    }
                }
                let tex_dir = dir.join("textures");
                if tex_dir.is_dir() {
                    let mut files: Vec<PathBuf> = std::fs::read_dir(&tex_dir)
                        .map_err(io_err(&tex_dir))?
                        .filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| {
                            p.extension().is_some_and(|e| {
                                let e = e.to_string_lossy().to_ascii_lowercase();
                                e == "png" || e == "jpg" || e == "jpeg"
                            })
                        })
                        .collect();
                    files.sort();
                    texture_entries.extend(
                        files
                            .into_iter()
                            .map(|p| (p, String::new(), String::new(), None)),
                    );
                }
            }
        }
        if models.is_empty() {
            return Err(SynthError::Manifest {
                path: index_path,
                reason: format!("no models in {}", dir.display()),
            });
        }
        let mut floors = Vec::new();
        let mut walls = Vec::new();
        for (path, licence, attribution, tileable) in texture_entries {
            let name = path
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            let kind = if name.starts_with("floor") {
                SurfaceKind::Floor
            } else if name.starts_with("wall") {
                SurfaceKind::Wall
            } else {
                continue;
            };
            let texture = cache.get(&path)?;
            let across = if name.contains("tile") { 1.2 } else { 1.0 };
            let tile_m = [
                across,
                across * texture.height as f64 / texture.width as f64,
            ];
            let t = SurfaceTexture {
                name,
                kind,
                texture,
                tile_m,
                tileable: tileable.unwrap_or(true),
                licence,
                attribution,
            };
            match kind {
                SurfaceKind::Floor => floors.push(t),
                SurfaceKind::Wall => walls.push(t),
            }
        }
        Ok(AssetLibrary {
            dir: dir.to_path_buf(),
            models,
            floors,
            walls,
        })
    }

    /// The models of a category.
    pub fn of_category(&self, category: Category) -> Vec<&AssetModel> {
        self.models
            .iter()
            .filter(|m| m.category == category)
            .collect()
    }

    /// The distinct categories, sorted by COCO id.
    pub fn categories(&self) -> Vec<Category> {
        let mut c: Vec<Category> = self.models.iter().map(|m| m.category).collect();
        c.sort_by_key(|c| c.coco_id());
        c.dedup();
        c
    }

    /// Distinct `(attribution, licence)` lines of every model and texture, sorted: what a
    /// README or figure caption showing renders from this library must credit.
    pub fn attributions(&self) -> Vec<String> {
        let mut set = std::collections::BTreeSet::new();
        for m in &self.models {
            if !m.attribution.is_empty() {
                set.insert(format!("{} [{}]", m.attribution, m.licence));
            }
        }
        for t in self.floors.iter().chain(&self.walls) {
            if !t.attribution.is_empty() {
                set.insert(format!("{} [{}]", t.attribution, t.licence));
            }
        }
        set.into_iter().collect()
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
}

fn sorted_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io_err(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn load_model(
    name: &str,
    category: Category,
    obj: &Path,
    scores: Option<DetectorScores>,
    [licence, attribution, source]: [String; 3],
    declared_size_m: Option<[f64; 3]>,
    declared_textures: Vec<String>,
    cache: &mut TextureCache,
) -> Result<AssetModel> {
    let import = ObjImport {
        units: Units::Metres,
        up: UpAxis::Y,
    };
    let mesh = Mesh::load_obj_textured_with(obj, import, cache)?;
    let file_size_m = mesh.size();
    let front = front_direction(name, category, &mesh, scores.as_ref());
    // The turn that brings `front` (a unit vector in x-z) to +Z.
    let yaw = -front[0].atan2(front[1]);
    let yaw = if yaw.abs() < 1e-9 { 0.0 } else { yaw };
    let mesh = if yaw == 0.0 {
        mesh
    } else {
        mesh.rotated_y(yaw).grounded()
    };
    let s = mesh.size();
    let mean_m = [s[0], s[2], s[1]];
    let builtin = CATALOG.iter().find(|e| e.coco_category() == Some(category));
    let placement = builtin.map_or(
        if mean_m[2] < 0.4 {
            Placement::OnSupport
        } else {
            Placement::Floor
        },
        |b| b.placement,
    );
    let furniture = FurnitureModel {
        name: name.to_owned(),
        category: Some(category),
        placement,
        support: builtin.is_some_and(|b| b.support),
        mesh: Arc::new(mesh),
        size: SizeDistribution {
            mean_m,
            sd_m: mean_m.map(|m| ASSET_SIZE_SD * m),
            source: format!("the asset's own metric size ({})", obj.display()),
        },
    };
    Ok(AssetModel {
        name: name.to_owned(),
        category,
        obj: obj.to_path_buf(),
        furniture,
        front_yaw_rad: yaw,
        file_size_m,
        declared_size_m,
        declared_textures,
        licence,
        attribution,
        source,
        scores,
    })
}

/// The model's front as a unit `[x, z]` direction (one of ±X, ±Z); see the module docs.
pub fn front_direction(
    name: &str,
    category: Category,
    mesh: &Mesh,
    scores: Option<&DetectorScores>,
) -> [f64; 2] {
    let size = mesh.size();
    match category.name() {
        "dining table" | "bench" => {
            return if size[2] > size[0] {
                [1.0, 0.0]
            } else {
                [0.0, 1.0]
            };
        }
        "chair" | "couch" | "bed" | "toilet" => {
            if let Some(back) = back_from_tall_part(mesh) {
                return [-back[0], -back[1]];
            }
        }
        _ => {}
    }
    let kit: [f64; 2] = if name.starts_with("kenney") {
        [0.0, -1.0]
    } else {
        [0.0, 1.0]
    };
    if let Some(s) = scores {
        let view = |az: f64| -> f64 {
            s.views
                .iter()
                .filter(|v| (v.0 - az).abs() < 1e-6)
                .map(|v| v.2 + v.3)
                .fold(0.0, f64::max)
        };
        // Cardinal direction (x, z) ↔ azimuth (sin az, cos az); diagonals are ±35° and ±135°.
        let dirs: [([f64; 2], f64, [f64; 2]); 4] = [
            ([0.0, 1.0], 0.0, [35.0, -35.0]),
            ([1.0, 0.0], 90.0, [35.0, 135.0]),
            ([0.0, -1.0], 180.0, [135.0, -135.0]),
            ([-1.0, 0.0], -90.0, [-35.0, -135.0]),
        ];
        let score = |i: usize| {
            let (_, az, d) = dirs[i];
            view(az) + 0.5 * (view(d[0]) + view(d[1]))
        };
        let kit_i = if kit[1] > 0.0 { 0 } else { 2 };
        let (best_i, best) = (0..4)
            .map(|i| (i, score(i)))
            .fold((kit_i, score(kit_i)), |a, b| if b.1 > a.1 { b } else { a });
        if best_i != kit_i && best >= score(kit_i) + 0.3 && view(dirs[best_i].1) >= 0.4 {
            return dirs[best_i].0;
        }
    }
    kit
}

/// The side (±X or ±Z) towards which the top 30 % of the mesh (area-weighted) is offset by
/// more than 10 % of the half-extent; `None` when centred.
fn back_from_tall_part(mesh: &Mesh) -> Option<[f64; 2]> {
    let (lo, hi) = mesh.bounds()?;
    let y_cut = lo.y + 0.7 * (hi.y - lo.y);
    let (cx, cz) = (0.5 * (lo.x + hi.x), 0.5 * (lo.z + hi.z));
    let (hx, hz) = (0.5 * (hi.x - lo.x), 0.5 * (hi.z - lo.z));
    let (mut sx, mut sz, mut sa) = (0.0, 0.0, 0.0);
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let centroid = (a.coords + b.coords + c.coords) / 3.0;
        if centroid.y < y_cut {
            continue;
        }
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        sx += area * centroid.x;
        sz += area * centroid.z;
        sa += area;
    }
    if sa <= 0.0 || hx <= 0.0 || hz <= 0.0 {
        return None;
    }
    let (ox, oz) = ((sx / sa - cx) / hx, (sz / sa - cz) / hz);
    if ox.abs().max(oz.abs()) < 0.1 {
        return None;
    }
    Some(if ox.abs() > oz.abs() {
        [ox.signum(), 0.0]
    } else {
        [0.0, oz.signum()]
    })
}

/// The default library folder, `../shared/assets` next to the workspace.
pub fn shared_assets_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/assets"))
}

/// Count of models per category (for reports).
pub fn category_counts(lib: &AssetLibrary) -> BTreeMap<&'static str, usize> {
    let mut m = BTreeMap::new();
    for a in &lib.models {
        *m.entry(a.category.name()).or_insert(0) += 1;
    }
    m
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::sync::OnceLock;

    /// The shared library, loaded once per test binary; fails (never skips) when absent.
    pub(crate) fn shared() -> &'static AssetLibrary {
        static LIB: OnceLock<AssetLibrary> = OnceLock::new();
        LIB.get_or_init(|| {
            let dir = shared_assets_dir();
            assert!(
                dir.join("index.json").exists(),
                "the shared asset library is missing: expected {} (../shared/assets next to \
                 the workspace, with index.json and models/)",
                dir.display()
            );
            AssetLibrary::load(&dir).unwrap_or_else(|e| panic!("loading {}: {e}", dir.display()))
        })
    }

    #[test]
    fn every_shared_model_loads_with_uvs_materials_and_the_declared_textures() {
        let lib = shared();
        assert_eq!(lib.models.len(), 64);
        assert_eq!(lib.categories().len(), 21);
        assert_eq!((lib.floors.len(), lib.walls.len()), (6, 5));
        for m in &lib.models {
            let mesh = &m.furniture.mesh;
            assert_eq!(mesh.uvs.len(), mesh.positions.len(), "{}", m.name);
            assert_eq!(
                mesh.triangle_materials.len(),
                mesh.triangles.len(),
                "{}",
                m.name
            );
            assert!(!mesh.materials.is_empty(), "{}", m.name);
            assert!(
                mesh.triangle_materials
                    .iter()
                    .all(|&i| (i as usize) < mesh.materials.len()),
                "{}",
                m.name
            );
            assert!(
                !m.licence.is_empty() && !m.attribution.is_empty(),
                "{}",
                m.name
            );
            // Declared sizes, before the front turn, to 1 cm.
            let d = m.declared_size_m.unwrap();
            for (got, want) in m.file_size_m.iter().zip(d) {
                assert!(
                    (got - want).abs() < 0.01,
                    "{}: {:?} vs {d:?}",
                    m.name,
                    m.file_size_m
                );
            }
            // Textures decoded at the declared sizes (one per distinct file).
            let mut files: Vec<&Arc<Texture>> = Vec::new();
            for mat in &mesh.materials {
                if let Some(t) = &mat.texture {
                    if !files.iter().any(|f| f.source == t.source) {
                        files.push(t);
                    }
                    assert_eq!(t.rgba.len(), 4 * (t.width * t.height) as usize);
                }
            }
            let mut got: Vec<String> = files
                .iter()
                .map(|t| format!("{}x{}", t.width, t.height))
                .collect();
            let mut want = m.declared_textures.clone();
            got.sort();
            want.sort();
            assert_eq!(got, want, "{}", m.name);
            // Alpha cut-outs exactly where the README says.
            let cut = mesh.materials.iter().any(|x| x.alpha_cutoff.is_some());
            assert_eq!(
                cut,
                m.name == "basemesh_wine_bottle" || m.name == "aws_vase_flowers",
                "{}",
                m.name
            );
            // The front turn is a quarter-turn multiple and keeps the size.
            let k = m.front_yaw_rad / std::f64::consts::FRAC_PI_2;
            assert!((k - k.round()).abs() < 1e-9, "{}", m.name);
            assert!(m.scores.is_some());
        }
        assert!(lib.models.iter().any(|m| !m.recognised()));
        let ratio = |n: &str| lib.models.iter().find(|m| m.name == n).unwrap().weight();
        assert!(ratio("quaternius_chair_2") > 5.0 * ratio("aws_chair_d"));
        assert!(lib.attributions().iter().any(|a| a.contains("CC-BY 3.0")));
        for t in lib.floors.iter().chain(&lib.walls) {
            assert!(t.tile_m[0] > 0.5 && t.tile_m[1] > 0.5, "{}", t.name);
        }
    }

    #[test]
    fn fronts_follow_the_documented_rules() {
        let lib = shared();
        let yaw = |n: &str| {
            lib.models
                .iter()
                .find(|m| m.name == n)
                .unwrap()
                .front_yaw_rad
                .to_degrees()
                .round() as i64
        };
        // The wall clock's and the AWS fridge's fronts are +Z already; the AWS TV's screen
        // faces +X (turned -90°); Kenney's fridge and TV face -Z (turned 180°).
        assert_eq!(yaw("aws_wall_clock"), 0);
        assert_eq!(yaw("aws_refrigerator_01"), 0);
        assert_eq!(yaw("aws_tv_01"), -90);
        assert_eq!(yaw("kenney_fridge").abs(), 180);
        assert_eq!(yaw("kenney_tv_modern").abs(), 180);
        // After the turn, thin things are thin along z.
        for n in ["aws_tv_01", "aws_wall_clock", "aws_computer_monitor"] {
            let m = lib.models.iter().find(|m| m.name == n).unwrap();
            let s = m.furniture.mesh.size();
            assert!(s[2] < s[0], "{n}: {s:?}");
        }
    }
}
