//! Typed rooms from a textured asset library ([`crate::assets`]): what
//! [`crate::room::Room::generate`] builds when the furniture library has assets.
//!
//! The room type is drawn from the seed (uniformly over [`RoomType::ALL`]); each type has its
//! own floor size range (intersected with [`RoomConfig::side_m`]) and furniture that belongs
//! together, because a detector's context — and the scale filter's and semantic map's
//! priors — are those of real rooms, not of random furniture:
//!
//! | type | floor sides | contents |
//! |---|---|---|
//! | living room | 4–7 m | a couch against a wall facing a TV (on a TV stand against the opposite wall, or, for a flat panel thinner than 12 cm, mounted on the wall above the stand); a low table (a dining-table model at 0.40–0.48 m: COCO labels coffee tables "dining table") in front of the couch with cups, bowls, books, vases, bottles; 1–3 potted plants; sometimes an armchair (chair) or a bench; a wall clock |
//! | bedroom | 3.2–5.5 m | a bed, headboard against a wall; 1–2 night tables beside it with books, cups, bottles, vases, a laptop; sometimes a potted plant, a chair, a TV on a dresser; a wall clock |
//! | kitchen | 3.2–6 m | a row along one wall of a refrigerator, counters (a microwave, bowls, cups, bottles on them), a kitchen sink and an oven, overflowing to other walls; a dining table with 2–4 chairs; sometimes a potted plant; a wall clock |
//! | dining room | 3.5–6.5 m | a dining table with 4–6 chairs and 3–7 bowls, cups, bottles, vases on it; 1–2 potted plants; sometimes a sideboard with a vase, bottles, books, and a TV; a wall clock |
//! | bathroom | 2.2–3.5 m | a toilet and a bathroom sink against walls; sometimes a shelf with bottles and cups, a small potted plant |
//! | office | 3–5 m | a desk (a dining-table model) against a wall with a chair facing it; on the desk a monitor (tv), a keyboard in front of it, a mouse beside it, sometimes a laptop, cups, books, bottles; sometimes a potted plant; a wall clock |
//!
//! Models are drawn within their category with [`AssetModel::weight`] (recognisable models
//! preferred); sinks and TVs are drawn from the names that fit the role (kitchen vs bathroom
//! sinks, monitors vs TVs) when the library has them. Supports that are not COCO objects (TV
//! stand, night table, counter, sideboard, shelf) are the built-in counter mesh at the role's
//! size, untextured clutter (never ground truth), as in generic rooms.
//!
//! Placement uses the generic generator's planner: footprints checked against the walls and
//! each other, small objects on support tops (only where rays cast down find the top under
//! their corners: round tables do not reach their bounding box's corners), settled by
//! rapier3d as in generic rooms (single-threaded, a fixed step count, so deterministic).
//! Three differences, because textured assets are not the generic boxes (see
//! [`crate::room`]): supports (tables, counters, stands) stand where planned as fixed
//! bodies with triangle-mesh colliders; small objects collide as their bounding boxes; floor
//! objects' hulls get a four-cornered base. parry's polyhedral contact features hold at most
//! four vertices, and assets' many-sided faces (an oval table top, a fridge's bottom) let
//! objects sink through them otherwise.
//! Wall-mounted objects (the clock; flat TVs) are placed on a wall — the clock's centre at
//! 1.5–2.0 m, below the ceiling — clear of everything planned below them, and kept there as
//! fixed bodies: physics does not drop them.
//!
//! Floor and walls are textured from the library ([`crate::room::Room::surface_materials`]):
//! tiles preferred in kitchens and bathrooms, carpet in bedrooms, wood or parquet elsewhere;
//! any wall texture; textures that show a seam when repeated are drawn less often. The ceiling
//! keeps the procedural appearance.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

use ardet_core::Category;

use crate::assets::{AssetLibrary, AssetModel, SurfaceTexture};
use crate::error::{Result, SynthError};
use crate::furniture::FurnitureLibrary;
use crate::furniture::{CATALOG, FurnitureModel, Placement, SizeDistribution};
use crate::material::Material;
use crate::rng::SynthRng;
use crate::room::{PlanItem, Planner, Room, RoomConfig, RoomType, sample_size};

impl Room {
    /// Generates a furnished room from a seed.
    ///
    /// With an asset library ([`FurnitureLibrary::assets`]) the room is a typed room (this
    /// module's `generate`); otherwise the generic furnished room of
    /// [`Room::generate_furnished`].
    pub fn generate(seed: u64, library: &FurnitureLibrary, config: &RoomConfig) -> Result<Room> {
        match &library.assets {
            Some(assets) => {
                config.validate()?;
                generate(seed, assets, config)
            }
            None => Room::generate_furnished(seed, library, config),
        }
    }
}

/// A typed room of the type drawn from the seed.
pub fn generate(seed: u64, assets: &AssetLibrary, config: &RoomConfig) -> Result<Room> {
    generate_typed(seed, RoomType::from_seed(seed), assets, config)
}

/// The non-COCO supports (the built-in counter mesh at each role's size).
struct Clutter {
    stand: FurnitureModel,
    night_table: FurnitureModel,
    counter: FurnitureModel,
    sideboard: FurnitureModel,
    shelf: FurnitureModel,
}

impl Clutter {
    fn new() -> Result<Clutter> {
        let entry = CATALOG
            .iter()
            .find(|e| e.stem == "counter")
            .ok_or_else(|| SynthError::Generation {
                reason: "the built-in counter mesh is missing".into(),
            })?;
        let mesh = Arc::new(entry.mesh());
        let model = |name: &str, mean_m: [f64; 3], sd_m: [f64; 3]| FurnitureModel {
            name: name.to_owned(),
            category: None,
            placement: Placement::Wall,
            support: true,
            mesh: mesh.clone(),
            size: SizeDistribution {
                mean_m,
                sd_m,
                source: format!("{name}: typical furniture sizes (clutter support)"),
            },
        };
        Ok(Clutter {
            stand: model("tv_stand", [1.4, 0.45, 0.5], [0.15, 0.03, 0.04]),
            night_table: model("night_table", [0.48, 0.42, 0.55], [0.04, 0.03, 0.03]),
            counter: model("counter", [1.2, 0.6, 0.9], [0.2, 0.02, 0.01]),
            sideboard: model("sideboard", [1.5, 0.45, 0.8], [0.2, 0.03, 0.05]),
            shelf: model("shelf", [0.7, 0.35, 0.8], [0.08, 0.03, 0.04]),
        })
    }
}

struct Builder<'a> {
    assets: &'a AssetLibrary,
    rng: SynthRng,
    planner: Planner<'a>,
    /// Occupied rectangles `[x0, z0, x1, z1]` on each item's top, in its frame.
    slots: Vec<Vec<[f64; 4]>>,
    height: f64,
    /// Each support's mesh as a parry triangle mesh (object frame), built when first used.
    tops: std::collections::HashMap<usize, parry3d::shape::TriMesh>,
}

/// `(wall index, along-wall coordinate)` of a wall item; walls 0: z = 0, 1: z = D, 2: x = 0,
/// 3: x = W (the generic planner's numbering).
type WallSpot = (usize, f64);

const OPPOSITE: [usize; 4] = [1, 0, 3, 2];

impl<'a> Builder<'a> {
    fn category(&self, name: &str) -> Vec<&'a AssetModel> {
        match Category::from_name(name) {
            Ok(c) => self
                .assets
                .models
                .iter()
                .filter(|m| m.category == c)
                .collect(),
            Err(_) => Vec::new(),
        }
    }

    /// A model of `category` (weighted by recognisability), preferring those `prefer`
    /// accepts.
    fn pick(
        &mut self,
        category: &str,
        prefer: &dyn Fn(&AssetModel) -> bool,
    ) -> Option<&'a FurnitureModel> {
        let all = self.category(category);
        let preferred: Vec<&AssetModel> = all.iter().copied().filter(|m| prefer(m)).collect();
        let pool = if preferred.is_empty() { all } else { preferred };
        if pool.is_empty() {
            return None;
        }
        let w: Vec<f64> = pool.iter().map(|m| m.weight()).collect();
        Some(&pool[self.rng.weighted(&w)].furniture)
    }

    fn any(&mut self, category: &str) -> Option<&'a FurnitureModel> {
        self.pick(category, &|_| true)
    }

    fn last(&self) -> usize {
        self.planner.items.len() - 1
    }

    fn wall_length(&self, wall: usize) -> f64 {
        if wall < 2 {
            self.planner.w
        } else {
            self.planner.d
        }
    }

    /// Places `model` with its back against `wall` (random when `None`) at `along` (random
    /// when `None`); returns the item index and its wall spot.
    fn on_wall(
        &mut self,
        model: &'a FurnitureModel,
        size: [f64; 3],
        wall: Option<usize>,
        along: Option<f64>,
    ) -> Option<(usize, WallSpot)> {
        let tries = if along.is_some() && wall.is_some() {
            4
        } else {
            24
        };
        for attempt in 0..tries {
            let k = wall.unwrap_or_else(|| self.rng.below(4));
            let len = self.wall_length(k);
            let half = 0.5 * size[0] + 0.05;
            if 2.0 * half >= len {
                continue;
            }
            let a = match along {
                Some(a) => {
                    a + if attempt == 0 {
                        0.0
                    } else {
                        self.rng.range(-0.3, 0.3)
                    }
                }
                None => self.rng.range(half, len - half),
            }
            .clamp(half, len - half);
            let off = 0.5 * size[1] + 0.04;
            let (w, d) = (self.planner.w, self.planner.d);
            let (x, z, yaw) = match k {
                0 => (a, off, 0.0),
                1 => (a, d - off, PI),
                2 => (off, a, FRAC_PI_2),
                _ => (w - off, a, -FRAC_PI_2),
            };
            if self.planner.try_place(model, size, x, z, yaw) {
                self.placed();
                return Some((self.last(), (k, a)));
            }
        }
        None
    }

    /// Places `model` on the floor at `(x, z, yaw)`.
    fn at(
        &mut self,
        model: &'a FurnitureModel,
        size: [f64; 3],
        x: f64,
        z: f64,
        yaw: f64,
    ) -> Option<usize> {
        if self.planner.try_place(model, size, x, z, yaw) {
            self.placed();
            Some(self.last())
        } else {
            None
        }
    }

    /// Book-keeping of a floor item just placed: supports stand where planned, as fixed
    /// bodies (their triangle meshes carry what is put on them; see
    /// [`crate::room`]'s asset-room physics).
    fn placed(&mut self) {
        self.slots.push(Vec::new());
        let i = self.last();
        if self.planner.items[i].model.support {
            self.planner.items[i].fixed = true;
        }
    }

    /// Whether the support's top is under the rectangle `rect` (its frame): rays cast down at
    /// its centre and at its corners (pulled 20 % towards the centre) meet the support's mesh
    /// within 1 cm of the top. A round or oval top does not reach its bounding box's corners.
    fn top_under(&mut self, support: usize, rect: [f64; 4]) -> bool {
        use parry3d::query::{Ray, RayCast};
        let top = self.planner.items[support].mesh_top;
        if !self.tops.contains_key(&support) {
            let mesh = &self.planner.items[support].mesh;
            let verts = mesh
                .positions
                .iter()
                .map(crate::room::to_glam_point)
                .collect();
            match parry3d::shape::TriMesh::new(verts, mesh.triangles.clone()) {
                Ok(t) => {
                    self.tops.insert(support, t);
                }
                Err(_) => return false,
            }
        }
        let Some(tri) = self.tops.get(&support) else {
            return false;
        };
        let (cx, cz) = (0.5 * (rect[0] + rect[2]), 0.5 * (rect[1] + rect[3]));
        let pull = |a: f64, c: f64| c + 0.8 * (a - c);
        [
            (cx, cz),
            (pull(rect[0], cx), pull(rect[1], cz)),
            (pull(rect[2], cx), pull(rect[1], cz)),
            (pull(rect[0], cx), pull(rect[3], cz)),
            (pull(rect[2], cx), pull(rect[3], cz)),
        ]
        .iter()
        .all(|&(x, z)| {
            let ray = Ray::new(
                crate::room::to_glam_point(&nalgebra::Point3::new(x, top + 0.05, z)),
                rapier3d::math::Vector::new(0.0, -1.0, 0.0),
            );
            tri.cast_local_ray(&ray, 0.06, false).is_some()
        })
    }

    /// Places `model` anywhere on the free floor, random yaw.
    fn anywhere(&mut self, model: &'a FurnitureModel, size: [f64; 3]) -> Option<usize> {
        let (w, d) = (self.planner.w, self.planner.d);
        for _ in 0..20 {
            let r = 0.5 * size[0].hypot(size[1]) + 0.05;
            if 2.0 * r >= w.min(d) {
                return None;
            }
            let (x, z) = (self.rng.range(r, w - r), self.rng.range(r, d - r));
            let yaw = self.rng.range(-PI, PI);
            if let Some(i) = self.at(model, size, x, z, yaw) {
                return Some(i);
            }
        }
        None
    }

    /// The world position of `(lx, lz)` in item `i`'s frame.
    fn world_of(&self, i: usize, lx: f64, lz: f64) -> (f64, f64) {
        let it: &PlanItem = &self.planner.items[i];
        let (s, c) = it.yaw.sin_cos();
        (it.x + c * lx + s * lz, it.z - s * lx + c * lz)
    }

    /// Puts `model` on item `support`'s top at `(lx, lz)` (its frame), turned `yaw_local`;
    /// `false` when it does not fit or overlaps what is there.
    fn on_top(
        &mut self,
        support: usize,
        model: &'a FurnitureModel,
        size: [f64; 3],
        lx: f64,
        lz: f64,
        yaw_local: f64,
    ) -> bool {
        let (ssize, top, syaw) = {
            let s = &self.planner.items[support];
            (s.size, s.mesh_top, s.yaw)
        };
        let (ys, yc) = yaw_local.sin_cos();
        let ax = 0.5 * (yc.abs() * size[0] + ys.abs() * size[1]);
        let az = 0.5 * (ys.abs() * size[0] + yc.abs() * size[1]);
        let rect = [lx - ax, lz - az, lx + ax, lz + az];
        let (hx, hz) = (0.5 * ssize[0] - 0.02, 0.5 * ssize[1] - 0.02);
        if rect[0] < -hx || rect[2] > hx || rect[1] < -hz || rect[3] > hz {
            return false;
        }
        if self.slots[support]
            .iter()
            .any(|o| rect[0] < o[2] && o[0] < rect[2] && rect[1] < o[3] && o[1] < rect[3])
        {
            return false;
        }
        if !self.top_under(support, rect) {
            return false;
        }
        self.slots[support].push(rect);
        let (x, z) = self.world_of(support, lx, lz);
        self.planner.push(model, size, x, z, syaw + yaw_local, top);
        self.slots.push(Vec::new());
        true
    }

    /// `n` small objects of `categories` at random free spots on `support`'s top.
    fn scatter(&mut self, support: usize, categories: &[&str], n: usize) {
        let ssize = self.planner.items[support].size;
        for _ in 0..n {
            let cat = categories[self.rng.below(categories.len())];
            let Some(model) = self.any(cat) else { continue };
            let size = sample_size(&mut self.rng, model);
            for attempt in 0..15 {
                let aligned = attempt >= 8 || size[0].hypot(size[1]) > 0.9 * ssize[1].min(ssize[0]);
                let yaw_local = if aligned {
                    self.rng.range(-0.12, 0.12)
                } else {
                    self.rng.range(-PI, PI)
                };
                let (hx, hz) = (0.5 * ssize[0], 0.5 * ssize[1]);
                let (lx, lz) = (self.rng.range(-hx, hx), self.rng.range(-hz, hz));
                if self.on_top(support, model, size, lx, lz, yaw_local) {
                    break;
                }
            }
        }
    }

    /// Mounts `model` on a wall (random, or `wall`), its centre at a height in `centre_y`
    /// (kept below the ceiling) and clear of everything planned so far; a fixed item.
    fn mount(
        &mut self,
        model: &'a FurnitureModel,
        size: [f64; 3],
        wall: Option<usize>,
        along: Option<f64>,
        centre_y: [f64; 2],
    ) -> Option<usize> {
        let (w, d) = (self.planner.w, self.planner.d);
        for _ in 0..30 {
            let k = wall.unwrap_or_else(|| self.rng.below(4));
            let len = self.wall_length(k);
            let half = 0.5 * size[0] + 0.1;
            if 2.0 * half >= len {
                continue;
            }
            let a = match along {
                Some(a) => (a + self.rng.range(-0.2, 0.2)).clamp(half, len - half),
                None => self.rng.range(half, len - half),
            };
            let cy = self
                .rng
                .range(centre_y[0], centre_y[1])
                .min(self.height - 0.05 - 0.5 * size[2]);
            let base_y = cy - 0.5 * size[2];
            let off = 0.5 * size[1] + 0.005;
            let (x, z, yaw) = match k {
                0 => (a, off, 0.0),
                1 => (a, d - off, PI),
                2 => (off, a, FRAC_PI_2),
                _ => (w - off, a, -FRAC_PI_2),
            };
            let f = Planner::footprint(size, x, z, yaw);
            let (y0, y1) = (base_y, base_y + size[2]);
            let margin = 0.05;
            let clear = self.planner.items.iter().all(|it| {
                let g = Planner::footprint(it.size, it.x, it.z, it.yaw);
                let (g0, g1) = (it.base_y, it.base_y + it.size[2]);
                !(f[0] < g[2] + margin
                    && g[0] < f[2] + margin
                    && f[1] < g[3] + margin
                    && g[1] < f[3] + margin
                    && y0 < g1 + margin
                    && g0 < y1 + margin)
            });
            if !clear || base_y < 0.05 {
                continue;
            }
            self.planner.push(model, size, x, z, yaw, base_y);
            let i = self.last();
            self.planner.items[i].fixed = true;
            self.planner.items[i].on_floor = false;
            self.slots.push(Vec::new());
            return Some(i);
        }
        None
    }

    /// The wall clock (1.5–2.0 m).
    fn clock(&mut self) {
        if let Some(m) = self.any("clock") {
            let size = sample_size(&mut self.rng, m);
            self.mount(m, size, None, None, [1.5, 2.0]);
        }
    }

    /// `n` potted plants against walls (slim ones when `slim`).
    fn plants(&mut self, n: usize, slim: bool) {
        for _ in 0..n {
            let m = if slim {
                self.pick("potted plant", &|m| {
                    let s = m.furniture.size.mean_m;
                    s[0].max(s[1]) < 0.45
                })
            } else {
                self.any("potted plant")
            };
            if let Some(m) = m {
                let size = sample_size(&mut self.rng, m);
                self.on_wall(m, size, None, None);
            }
        }
    }

    /// A table at the room centre area (random yaw) with `n_chairs` chairs facing it on its
    /// long sides; returns the table's index.
    fn dining_set(&mut self, table_size: Option<[f64; 3]>, n_chairs: [usize; 2]) -> Option<usize> {
        let (w, d) = (self.planner.w, self.planner.d);
        // Prefer tables that leave room for chairs all round.
        let room_min = w.min(d);
        let table = self.pick("dining table", &|m| {
            let s = m.furniture.size.mean_m;
            s[0].hypot(s[1]) + 1.3 < room_min
        })?;
        let size = table_size.unwrap_or_else(|| sample_size(&mut self.rng, table));
        let mut found = None;
        for _ in 0..30 {
            // Square to the walls: footprints are checked as axis-aligned boxes, and a turned
            // table's box would push its chairs away.
            let yaw = if self.rng.chance(0.5) { 0.0 } else { FRAC_PI_2 };
            let margin = 0.5 * size[0].hypot(size[1]) + 0.6;
            if 2.0 * margin >= w.min(d) {
                // Too tight for chairs all round: let the table stand closer to the walls.
                let m2 = 0.5 * size[0].hypot(size[1]) + 0.05;
                if 2.0 * m2 >= w.min(d) {
                    return None;
                }
                let (x, z) = (self.rng.range(m2, w - m2), self.rng.range(m2, d - m2));
                if let Some(i) = self.at(table, size, x, z, yaw) {
                    found = Some(i);
                    break;
                }
                continue;
            }
            let (x, z) = (
                self.rng.range(margin, w - margin),
                self.rng.range(margin, d - margin),
            );
            if let Some(i) = self.at(table, size, x, z, yaw) {
                found = Some(i);
                break;
            }
        }
        let t = found?;
        let tsize = self.planner.items[t].size;
        let tyaw = self.planner.items[t].yaw;
        // No more chairs per side than fit along it (0.5 m a chair).
        let fit = 2 * ((tsize[0] / 0.5).floor() as usize).max(1);
        let n = self.rng.int_in(n_chairs[0], n_chairs[1]).min(fit);
        let per_side = n.div_ceil(2).max(1) as f64;
        for k in 0..n {
            let Some(chair) = self.any("chair") else {
                break;
            };
            let cs = sample_size(&mut self.rng, chair);
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let slot = (k / 2) as f64;
            let lx = (slot + 0.5 - 0.5 * per_side) * (tsize[0] / per_side);
            let lz = side * (0.5 * tsize[1] + 0.5 * cs[1] + 0.15);
            let (cx, cz) = self.world_of(t, lx, lz);
            // The chair's front (+Z) faces the table.
            let yaw = if side > 0.0 { tyaw + PI } else { tyaw } + self.rng.range(-0.15, 0.15);
            self.at(chair, cs, cx, cz, yaw);
        }
        Some(t)
    }
}

const TABLEWARE: &[&str] = &["cup", "bowl", "bottle", "vase"];

/// A typed room of the given type (see the `layout` module of `ardet-synth`).
pub fn generate_typed(
    seed: u64,
    kind: RoomType,
    assets: &AssetLibrary,
    config: &RoomConfig,
) -> Result<Room> {
    config.validate()?;
    if assets.models.is_empty() {
        return Err(SynthError::Generation {
            reason: "the asset library is empty".into(),
        });
    }
    let clutter = Clutter::new()?;
    let mut rng = SynthRng::derive(seed, 1);
    let [lo, hi] = kind.sides();
    let lo = lo.clamp(config.side_m[0], config.side_m[1]);
    let hi = hi.clamp(lo, config.side_m[1]);
    let w = rng.range(lo, hi);
    let d = rng.range(lo, hi);
    let h = rng.range(config.height_m[0], config.height_m[1]);
    let mut b = Builder {
        assets,
        rng,
        planner: Planner {
            w,
            d,
            items: Vec::new(),
            flat_bases: true,
        },
        slots: Vec::new(),
        height: h,
        tops: std::collections::HashMap::new(),
    };
    match kind {
        RoomType::LivingRoom => living_room(&mut b, &clutter),
        RoomType::Bedroom => bedroom(&mut b, &clutter),
        RoomType::Kitchen => kitchen(&mut b, &clutter),
        RoomType::DiningRoom => dining_room(&mut b, &clutter),
        RoomType::Bathroom => bathroom(&mut b, &clutter),
        RoomType::Office => office(&mut b),
    }
    let Builder {
        mut rng, planner, ..
    } = b;
    let mut objects = planner.settle(config, &mut rng, [w, h, d])?;
    for (i, o) in objects.iter_mut().enumerate() {
        o.id = i as u32;
    }
    let mut srng = SynthRng::derive(seed, 2);
    let [floor, ceiling, wall] = crate::room::procedural_surfaces(&mut srng);
    let floor_weight = |t: &SurfaceTexture| {
        let n = t.name.as_str();
        let k = match kind {
            // The ceramic tiles are seamless by construction (index.json's seam ratio counts
            // the grout): weighted up so kitchens and bathrooms are mostly tiled.
            RoomType::Kitchen | RoomType::Bathroom if n.contains("tile") => 12.0,
            RoomType::Bedroom if n.contains("carpet") => 3.0,
            RoomType::Kitchen | RoomType::Bathroom if n.contains("carpet") => 0.1,
            _ if n.contains("tile") => 0.3,
            _ => 1.0,
        };
        k * if t.tileable { 1.0 } else { 0.3 }
    };
    let choose =
        |rng: &mut SynthRng, list: &[SurfaceTexture], weight: &dyn Fn(&SurfaceTexture) -> f64| {
            if list.is_empty() {
                return None;
            }
            let w: Vec<f64> = list.iter().map(weight).collect();
            let t = &list[rng.weighted(&w)];
            Some((
                Material {
                    name: t.name.clone(),
                    albedo_linear: [1.0; 3],
                    texture: Some(t.texture.clone()),
                    alpha_cutoff: None,
                },
                t.tile_m,
            ))
        };
    let floor_mat = choose(&mut srng, &assets.floors, &floor_weight);
    let wall_mat = choose(&mut srng, &assets.walls, &|t| {
        if t.tileable { 1.0 } else { 0.3 }
    });
    let tile = |m: &Option<(Material, [f64; 2])>| m.as_ref().map_or([1.0; 2], |m| m.1);
    Ok(Room {
        size_m: [w, h, d],
        objects,
        surfaces: [floor, ceiling, wall],
        surface_tile_m: [tile(&floor_mat), [1.0; 2], tile(&wall_mat)],
        surface_materials: [floor_mat.map(|m| m.0), None, wall_mat.map(|m| m.0)],
        kind: Some(kind),
    })
}

fn is_flat_tv(m: &FurnitureModel) -> bool {
    m.size.mean_m[1] < 0.12
}

fn living_room<'a>(b: &mut Builder<'a>, c: &'a Clutter) {
    let couch = b.any("couch").and_then(|m| {
        let s = sample_size(&mut b.rng, m);
        b.on_wall(m, s, None, None)
    });
    let tv_wall = couch.map(|(_, (k, a))| (OPPOSITE[k], a));
    // The TV: a real TV rather than a monitor when there is one.
    if let Some(tv) = b.pick("tv", &|m| {
        !m.name.contains("computer") && !m.name.contains("monitor")
    }) {
        let ts = sample_size(&mut b.rng, tv);
        let ss = [
            (ts[0] + b.rng.range(0.2, 0.6)).max(1.0),
            (ts[1] + 0.1).max(0.42),
            b.rng.range(0.45, 0.6),
        ];
        let stand = b
            .on_wall(&c.stand, ss, tv_wall.map(|t| t.0), tv_wall.map(|t| t.1))
            .or_else(|| b.on_wall(&c.stand, ss, None, None));
        if let Some((si, (k, a))) = stand {
            let top = b.planner.items[si].mesh_top;
            if is_flat_tv(tv) {
                // A flat panel on the wall above the stand.
                let cy = top + 0.15 + 0.5 * ts[2];
                b.mount(tv, ts, Some(k), Some(a), [cy, cy + 0.2]);
            } else {
                let lz = -0.5 * ss[1] + 0.5 * ts[1] + 0.04;
                b.on_top(si, tv, ts, 0.0, lz, 0.0);
            }
            let n = b.rng.int_in(0, 2);
            b.scatter(si, &["book", "vase", "bottle"], n);
        }
    }
    // The low table in front of the couch.
    if let Some((ci, _)) = couch
        && let Some(t) = b.any("dining table")
    {
        let cs = b.planner.items[ci].size;
        let size = [
            b.rng.range(0.9, 1.3).min(cs[0]),
            b.rng.range(0.5, 0.7),
            b.rng.range(0.4, 0.48),
        ];
        let gap = b.rng.range(0.35, 0.5);
        let (x, z) = b.world_of(ci, 0.0, 0.5 * cs[1] + gap + 0.5 * size[1]);
        let yaw = b.planner.items[ci].yaw;
        if let Some(ti) = b.at(t, size, x, z, yaw) {
            let n = b.rng.int_in(1, 4);
            b.scatter(ti, &["cup", "bowl", "book", "vase", "bottle"], n);
        }
    }
    let n = b.rng.int_in(1, 3);
    b.plants(n, false);
    if b.rng.chance(0.5)
        && let Some(chair) = b.any("chair")
    {
        let s = sample_size(&mut b.rng, chair);
        b.anywhere(chair, s);
    }
    if b.rng.chance(0.3)
        && let Some(bench) = b.any("bench")
    {
        let s = sample_size(&mut b.rng, bench);
        b.on_wall(bench, s, None, None);
    }
    b.clock();
}

fn bedroom<'a>(b: &mut Builder<'a>, c: &'a Clutter) {
    let bed = b.any("bed").and_then(|m| {
        let s = sample_size(&mut b.rng, m);
        b.on_wall(m, s, None, None)
    });
    if let Some((bi, _)) = bed {
        let bs = b.planner.items[bi].size;
        let yaw = b.planner.items[bi].yaw;
        let n = b.rng.int_in(1, 2);
        for k in 0..n {
            let ns = sample_size(&mut b.rng, &c.night_table);
            let side = if k == 0 { 1.0 } else { -1.0 };
            let lx = side * (0.5 * bs[0] + 0.06 + 0.5 * ns[0]);
            let lz = -0.5 * bs[1] + 0.5 * ns[1];
            let (x, z) = b.world_of(bi, lx, lz);
            if let Some(ni) = b.at(&c.night_table, ns, x, z, yaw) {
                let m = b.rng.int_in(1, 2);
                b.scatter(ni, &["book", "cup", "bottle", "vase", "laptop"], m);
            }
        }
    }
    if b.rng.chance(0.6) {
        b.plants(1, false);
    }
    if b.rng.chance(0.4)
        && let Some(chair) = b.any("chair")
    {
        let s = sample_size(&mut b.rng, chair);
        b.anywhere(chair, s);
    }
    if b.rng.chance(0.4) {
        let ds = sample_size(&mut b.rng, &c.sideboard);
        if let Some((di, _)) = b.on_wall(&c.sideboard, ds, None, None) {
            if let Some(tv) = b.pick("tv", &|m| m.furniture.size.mean_m[1] >= 0.12) {
                let ts = sample_size(&mut b.rng, tv);
                b.on_top(di, tv, ts, 0.0, -0.5 * ds[1] + 0.5 * ts[1] + 0.04, 0.0);
            }
            let n = b.rng.int_in(0, 2);
            b.scatter(di, &["book", "vase"], n);
        }
    }
    b.clock();
}

fn kitchen<'a>(b: &mut Builder<'a>, c: &'a Clutter) {
    // The row: fridge at one end, then counters, the sink and the oven in a random order.
    let mut row: Vec<(&'a FurnitureModel, [f64; 3])> = Vec::new();
    let fridge = b.any("refrigerator");
    let mut middle: Vec<&'a FurnitureModel> = Vec::new();
    middle.push(&c.counter);
    if let Some(s) = b.pick("sink", &|m| m.name.contains("kitchen")) {
        middle.push(s);
    }
    if let Some(o) = b.any("oven") {
        middle.push(o);
    }
    if b.rng.chance(0.6) {
        middle.push(&c.counter);
    }
    for i in (1..middle.len()).rev() {
        let j = b.rng.below(i + 1);
        middle.swap(i, j);
    }
    if let Some(f) = fridge {
        row.push((f, sample_size(&mut b.rng, f)));
    }
    for m in middle {
        row.push((m, sample_size(&mut b.rng, m)));
    }
    let k = b.rng.below(4);
    let len = b.wall_length(k);
    let mut along = 0.08;
    let mut counters = Vec::new();
    for (m, s) in row {
        let placed = if along + s[0] + 0.08 <= len {
            let spot = b.on_wall(m, s, Some(k), Some(along + 0.5 * s[0]));
            if spot.is_some() {
                along += s[0] + 0.06;
            }
            spot.or_else(|| b.on_wall(m, s, None, None))
        } else {
            b.on_wall(m, s, None, None)
        };
        if let Some((i, _)) = placed
            && m.category.is_none()
        {
            counters.push(i);
        }
    }
    for (n, &ci) in counters.iter().enumerate() {
        if n == 0
            && let Some(mw) = b.any("microwave")
        {
            let ms = sample_size(&mut b.rng, mw);
            let cs = b.planner.items[ci].size;
            let lx = b.rng.range(-0.25, 0.25) * cs[0];
            b.on_top(ci, mw, ms, lx, -0.5 * cs[1] + 0.5 * ms[1] + 0.04, 0.0);
        }
        let m = b.rng.int_in(1, 4);
        b.scatter(ci, &["bowl", "cup", "bottle", "vase"], m);
    }
    if let Some(t) = b.dining_set(None, [2, 4]) {
        let n = b.rng.int_in(0, 3);
        b.scatter(t, TABLEWARE, n);
    }
    if b.rng.chance(0.4) {
        b.plants(1, true);
    }
    b.clock();
}

fn dining_room<'a>(b: &mut Builder<'a>, c: &'a Clutter) {
    if let Some(t) = b.dining_set(None, [4, 6]) {
        let n = b.rng.int_in(3, 7);
        b.scatter(t, TABLEWARE, n);
    }
    let n = b.rng.int_in(1, 2);
    b.plants(n, false);
    if b.rng.chance(0.5) {
        let ss = sample_size(&mut b.rng, &c.sideboard);
        if let Some((si, _)) = b.on_wall(&c.sideboard, ss, None, None) {
            if b.rng.chance(0.5)
                && let Some(tv) = b.pick("tv", &|m| m.furniture.size.mean_m[1] >= 0.12)
            {
                let ts = sample_size(&mut b.rng, tv);
                b.on_top(si, tv, ts, 0.0, -0.5 * ss[1] + 0.5 * ts[1] + 0.04, 0.0);
            }
            let m = b.rng.int_in(1, 3);
            b.scatter(si, &["vase", "bottle", "book"], m);
        }
    }
    b.clock();
}

fn bathroom<'a>(b: &mut Builder<'a>, c: &'a Clutter) {
    if let Some(t) = b.any("toilet") {
        let s = sample_size(&mut b.rng, t);
        b.on_wall(t, s, None, None);
    }
    if let Some(sink) = b.pick("sink", &|m| m.name.contains("bathroom")) {
        let s = sample_size(&mut b.rng, sink);
        b.on_wall(sink, s, None, None);
    }
    if b.rng.chance(0.6) {
        let ss = sample_size(&mut b.rng, &c.shelf);
        if let Some((si, _)) = b.on_wall(&c.shelf, ss, None, None) {
            let n = b.rng.int_in(1, 3);
            b.scatter(si, &["bottle", "cup"], n);
        }
    }
    if b.rng.chance(0.4) {
        b.plants(1, true);
    }
}

fn office(b: &mut Builder<'_>) {
    let desk = b.any("dining table").and_then(|m| {
        let s = sample_size(&mut b.rng, m);
        b.on_wall(m, s, None, None)
    });
    if let Some((di, _)) = desk {
        let ds = b.planner.items[di].size;
        let yaw = b.planner.items[di].yaw;
        if let Some(chair) = b.any("chair") {
            let cs = sample_size(&mut b.rng, chair);
            let lx = b.rng.range(-0.15, 0.15) * ds[0];
            let (x, z) = b.world_of(di, lx, 0.5 * ds[1] + 0.5 * cs[1] + 0.1);
            let cyaw = yaw + PI + b.rng.range(-0.2, 0.2);
            b.at(chair, cs, x, z, cyaw);
        }
        // Monitor at the back, keyboard in front of it, mouse to its right.
        let mx = b.rng.range(-0.15, 0.15) * ds[0];
        let mut front_z = -0.5 * ds[1] + 0.04;
        if let Some(tv) = b.pick("tv", &|m| {
            m.name.contains("computer") || m.name.contains("monitor")
        }) {
            let ts = sample_size(&mut b.rng, tv);
            let lz = -0.5 * ds[1] + 0.5 * ts[1] + 0.04;
            if b.on_top(di, tv, ts, mx, lz, 0.0) {
                front_z = lz + 0.5 * ts[1];
            }
        }
        let mut kb_right = mx + 0.25;
        if let Some(kb) = b.any("keyboard") {
            let ks = sample_size(&mut b.rng, kb);
            let lz = front_z + 0.08 + 0.5 * ks[1];
            let turn = b.rng.range(-0.1, 0.1);
            if b.on_top(di, kb, ks, mx, lz, turn) {
                kb_right = mx + 0.5 * ks[0];
            }
            if let Some(mouse) = b.any("mouse") {
                let ms = sample_size(&mut b.rng, mouse);
                let lx = kb_right + 0.06 + 0.5 * ms[0];
                let turn = b.rng.range(-0.2, 0.2);
                if !b.on_top(di, mouse, ms, lx, lz, turn) {
                    b.scatter(di, &["mouse"], 1);
                }
            }
        }
        if b.rng.chance(0.5) {
            b.scatter(di, &["laptop"], 1);
        }
        let n = b.rng.int_in(0, 2);
        b.scatter(di, &["cup", "book", "bottle"], n);
    }
    if b.rng.chance(0.6) {
        b.plants(1, false);
    }
    b.clock();
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::assets::tests::shared;
    use crate::furniture::FurnitureLibrary;
    use crate::generate::{FurnitureSource, SynthConfig, generate_dataset, generate_session_with};
    use crate::room::PlacedObject;
    use crate::room::tests::{check_room_except, world_min_max_y};
    use std::collections::BTreeSet;

    /// Wall clocks, and flat TVs (mounted above their stand).
    pub(crate) fn is_mounted(o: &PlacedObject) -> bool {
        o.category
            .is_some_and(|c| c.name() == "clock" || (c.name() == "tv" && o.extent_m[1] < 0.12))
            && world_min_max_y(o).0 > 0.3
    }

    fn categories(room: &Room) -> BTreeSet<&'static str> {
        room.objects
            .iter()
            .filter_map(|o| o.category.map(|c| c.name()))
            .collect()
    }

    #[test]
    fn every_room_type_has_its_furniture_rests_and_does_not_interpenetrate() {
        let lib = shared();
        let config = RoomConfig::default();
        for kind in RoomType::ALL {
            for seed in 0..2 {
                let room = generate_typed(seed, kind, lib, &config).unwrap();
                assert_eq!(room.kind, Some(kind));
                let cats = categories(&room);
                for c in kind.core_categories() {
                    assert!(
                        cats.contains(c),
                        "{} seed {seed}: no {c} in {cats:?}",
                        kind.name()
                    );
                }
                match kind {
                    RoomType::LivingRoom | RoomType::DiningRoom | RoomType::Kitchen => {
                        assert!(
                            TABLEWARE.iter().any(|t| cats.contains(t)),
                            "{}: no small objects {cats:?}",
                            kind.name()
                        );
                    }
                    _ => {}
                }
                check_room_except(&room, &is_mounted);
                // Textured floor and walls; the ceiling stays procedural.
                assert!(room.surface_materials[0].is_some() && room.surface_materials[2].is_some());
                assert!(room.surface_materials[1].is_none());
                for (m, surface) in room.surfaces_inward() {
                    if surface != 1 {
                        assert_eq!(m.uvs.len(), 4);
                        assert_eq!(m.triangle_materials, vec![0, 0]);
                    }
                }
                // Objects from the library carry their textured meshes.
                for o in room.objects.iter().filter(|o| o.category.is_some()) {
                    assert_eq!(o.mesh.uvs.len(), o.mesh.positions.len(), "{}", o.name);
                    assert!(!o.mesh.materials.is_empty(), "{}", o.name);
                }
            }
        }
    }

    #[test]
    fn the_clock_hangs_on_a_wall_between_1_5_and_2_m() {
        let lib = shared();
        let mut n = 0;
        for seed in 0..4 {
            let room =
                generate_typed(seed, RoomType::LivingRoom, lib, &RoomConfig::default()).unwrap();
            let [w, _, d] = room.size_m;
            for o in room
                .objects
                .iter()
                .filter(|o| o.category.is_some_and(|c| c.name() == "clock"))
            {
                n += 1;
                let c = o.centre();
                assert!((1.5 - 1e-9..=2.0 + 1e-9).contains(&c.y), "clock at {}", c.y);
                let to_wall = c.x.min(w - c.x).min(c.z).min(d - c.z);
                assert!(to_wall < 0.05, "clock {to_wall} m from the nearest wall");
                // Upright and facing into the room: its +Z points away from the nearest wall.
                let front = o.world_from_object.rotation * nalgebra::Vector3::z();
                assert!(front.y.abs() < 1e-6);
                let inward = if to_wall == c.z {
                    nalgebra::Vector3::z()
                } else if to_wall == d - c.z {
                    -nalgebra::Vector3::z()
                } else if to_wall == c.x {
                    nalgebra::Vector3::x()
                } else {
                    -nalgebra::Vector3::x()
                };
                assert!(front.dot(&inward) > 0.9, "{front:?} vs {inward:?}");
            }
        }
        assert_eq!(n, 4);
    }

    fn asset_config() -> SynthConfig {
        let mut c = SynthConfig {
            furniture: FurnitureSource::Assets(crate::assets::shared_assets_dir()),
            ..SynthConfig::default()
        };
        c.trajectory.frames = [3, 3];
        c.render.width = 96;
        c.render.height = 72;
        c
    }

    #[test]
    fn asset_sessions_are_deterministic_with_one_and_two_threads_and_list_every_object() {
        let config = asset_config();
        let mut outputs = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            outputs.push(pool.install(|| generate_dataset(3, 5, &config)).unwrap());
        }
        assert_eq!(outputs[0], outputs[1]);
        // Every object of the room is in the session's objects, with its extent and pose.
        let lib = FurnitureLibrary::from_assets(shared().clone());
        for (i, s) in outputs[0].iter().enumerate() {
            let seed = crate::generate::room_seed(5, i);
            let room = Room::generate(seed, &lib, &config.room).unwrap();
            assert_eq!(s.objects.len(), room.objects.len());
            for (info, o) in s.objects.iter().zip(&room.objects) {
                assert_eq!((info.id, info.category), (o.id, o.category));
                assert_eq!(info.extent_m, o.extent_m);
                assert_eq!(info.world_from_object, o.world_from_object);
            }
            let gt = s.gt_original.as_ref().unwrap();
            assert!(gt.iter().all(|f| {
                f.instances
                    .iter()
                    .all(|g| (g.object_id as usize) < s.objects.len())
            }));
        }
        // A session from a pre-loaded library matches.
        let again = generate_session_with(crate::generate::room_seed(5, 0), &config, &lib).unwrap();
        assert_eq!(again, outputs[0][0]);
    }

    #[test]
    fn room_types_are_drawn_from_the_seed() {
        let kinds: BTreeSet<&str> = (0..60).map(|s| RoomType::from_seed(s).name()).collect();
        assert_eq!(kinds.len(), 6);
    }
}
