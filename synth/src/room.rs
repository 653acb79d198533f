//! Rooms and furniture placement: walls, floor and ceiling; furniture dropped with random yaw
//! and settled by rapier3d; small objects on tables and counters.
//!
//! With a textured asset library ([`crate::furniture::FurnitureLibrary::assets`]), rooms are
//! typed rooms instead (`layout`, [`crate::room::RoomType`]): the same planner and physics, furniture arranged
//! by room type, textured floor and walls ([`Room::surface_materials`]). Without one (the
//! default) generation is exactly what it always was.
//!
//! The physics runs single-threaded (rapier3d without its `parallel` feature) for a fixed
//! number of steps, so placement is a pure function of the seed. glam types (rapier/parry) are
//! converted to and from nalgebra only in this module's physics boundary helpers.

use std::sync::Arc;

use ardet_core::Category;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::dynamics::RigidBodyBuilder;
use rapier3d::geometry::ColliderBuilder;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::pipeline::PhysicsWorld;

use crate::error::{Result, SynthError, config_err};
use crate::furniture::{FurnitureLibrary, FurnitureModel, Placement};
use crate::material::Material;
use crate::mesh::Mesh;
use crate::rng::SynthRng;

/// The kind of room built from an asset library (typed rooms: [`Room::generate`] with an asset library).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomType {
    /// Couch facing a TV, low table, plants, clock.
    LivingRoom,
    /// Bed, night tables with small objects, clock.
    Bedroom,
    /// Fridge, oven, sink, counters with a microwave, a table with chairs, clock.
    Kitchen,
    /// A table with chairs and tableware, plants, clock.
    DiningRoom,
    /// Toilet, sink.
    Bathroom,
    /// Desk with chair, monitor, keyboard, mouse, laptop; clock.
    Office,
}

impl RoomType {
    /// Every type, in the order [`RoomType::from_seed`] draws from.
    pub const ALL: [RoomType; 6] = [
        RoomType::LivingRoom,
        RoomType::Bedroom,
        RoomType::Kitchen,
        RoomType::DiningRoom,
        RoomType::Bathroom,
        RoomType::Office,
    ];

    /// The type of the room with this seed (uniform over [`RoomType::ALL`]).
    pub fn from_seed(seed: u64) -> RoomType {
        let mut rng = SynthRng::derive(seed, 7);
        RoomType::ALL[rng.below(RoomType::ALL.len())]
    }

    /// Snake-case name (`living_room`).
    pub fn name(self) -> &'static str {
        match self {
            RoomType::LivingRoom => "living_room",
            RoomType::Bedroom => "bedroom",
            RoomType::Kitchen => "kitchen",
            RoomType::DiningRoom => "dining_room",
            RoomType::Bathroom => "bathroom",
            RoomType::Office => "office",
        }
    }

    /// The categories every room of this type contains (when the library has them and the
    /// room is at least its type's smallest size).
    pub fn core_categories(self) -> &'static [&'static str] {
        match self {
            RoomType::LivingRoom => &["couch", "tv", "potted plant", "clock"],
            RoomType::Bedroom => &["bed", "clock"],
            RoomType::Kitchen => &["refrigerator", "oven", "sink", "clock"],
            RoomType::DiningRoom => &["dining table", "chair", "clock"],
            RoomType::Bathroom => &["toilet", "sink"],
            RoomType::Office => &["dining table", "chair", "tv", "keyboard", "mouse", "clock"],
        }
    }

    pub(crate) fn sides(self) -> [f64; 2] {
        match self {
            RoomType::LivingRoom => [4.0, 7.0],
            RoomType::Bedroom => [3.2, 5.5],
            RoomType::Kitchen => [3.2, 6.0],
            RoomType::DiningRoom => [3.5, 6.5],
            RoomType::Bathroom => [2.2, 3.5],
            RoomType::Office => [3.0, 5.0],
        }
    }
}

/// Room generation parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct RoomConfig {
    /// Range of the floor's side lengths `[min, max]`, metres (spec §6: 3–9 m).
    pub side_m: [f64; 2],
    /// Range of the ceiling height, metres (2.5–3.0 m: residential ceilings).
    pub height_m: [f64; 2],
    /// Floor objects per square metre of floor (0.3: a furnished living room of 20 m² holds
    /// about 6 pieces plus a dining set).
    pub floor_objects_per_m2: f64,
    /// Cap on floor objects (keeps the largest rooms walkable).
    pub max_floor_objects: usize,
    /// Probability of a dining table with 2–6 chairs (chairs are COCO's most common indoor
    /// class and the paper's data set's most common object).
    pub dining_set_probability: f64,
    /// Probability of a counter (a clutter support for small objects) against a wall.
    pub counter_probability: f64,
    /// Range of small objects per support surface.
    pub small_per_support: [usize; 2],
    /// Physics steps at 60 Hz (180 = 3 s: objects dropped from 1 cm settle in well under 1 s).
    pub settle_steps: usize,
    /// Height above its resting surface from which each object is dropped, metres.
    pub drop_height_m: f64,
}

impl Default for RoomConfig {
    fn default() -> Self {
        RoomConfig {
            side_m: [3.0, 9.0],
            height_m: [2.5, 3.0],
            floor_objects_per_m2: 0.3,
            max_floor_objects: 16,
            dining_set_probability: 0.85,
            counter_probability: 0.8,
            small_per_support: [2, 6],
            settle_steps: 180,
            drop_height_m: 0.01,
        }
    }
}

impl RoomConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.side_m[0] >= 2.0 && self.side_m[0] <= self.side_m[1] && self.side_m[1] <= 50.0) {
            return Err(config_err(
                "room.side_m",
                format!("{:?}: need 2 ≤ min ≤ max ≤ 50", self.side_m),
            ));
        }
        if !(self.height_m[0] >= 2.0
            && self.height_m[0] <= self.height_m[1]
            && self.height_m[1] <= 10.0)
        {
            return Err(config_err(
                "room.height_m",
                format!("{:?}: need 2 ≤ min ≤ max ≤ 10", self.height_m),
            ));
        }
        for (f, v) in [
            ("room.floor_objects_per_m2", self.floor_objects_per_m2),
            ("room.dining_set_probability", self.dining_set_probability),
            ("room.counter_probability", self.counter_probability),
            ("room.drop_height_m", self.drop_height_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(f, format!("{v}: need a finite value ≥ 0")));
            }
        }
        if self.small_per_support[0] > self.small_per_support[1] {
            return Err(config_err("room.small_per_support", "min > max"));
        }
        Ok(())
    }
}

/// A surface pattern of the procedural texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pattern {
    /// Plain colour.
    Plain,
    /// 3D checkerboard.
    Checker,
    /// Stripes along the object's x axis (wood grain, fabric).
    Stripes,
    /// Value noise (stone, foliage).
    Noise,
}

/// How an object looks in the renders.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Appearance {
    /// Base albedo, linear `[r, g, b]` in `[0, 1]`.
    pub colour: [f32; 3],
    /// Texture pattern.
    pub pattern: Pattern,
    /// Pattern period, metres.
    pub pattern_scale_m: f32,
}

/// One placed object.
#[derive(Debug, Clone)]
pub struct PlacedObject {
    /// Stable id within the session (index in [`Room::objects`]).
    pub id: u32,
    /// Model name (file stem).
    pub name: String,
    /// COCO category; `None` for clutter (rendered and hit by rays, never ground truth).
    pub category: Option<Category>,
    /// The mesh at this instance's size, in the object frame (grounded, front +Z).
    pub mesh: Arc<Mesh>,
    /// The settled pose.
    pub world_from_object: Isometry3<f64>,
    /// The instance's size `[width, depth, height]`, metres.
    pub extent_m: [f64; 3],
    /// Whether small objects were put on it.
    pub support: bool,
    /// Render appearance.
    pub appearance: Appearance,
}

impl PlacedObject {
    /// The object's centre in the world (the centre of its object-frame bounds).
    pub fn centre(&self) -> Point3<f64> {
        self.world_from_object * Point3::new(0.0, 0.5 * self.extent_m[2], 0.0)
    }

    /// The convex hull collider used by the physics (and the interpenetration test).
    pub fn hull(&self) -> Option<parry3d::shape::SharedShape> {
        let pts: Vec<Vector> = self.mesh.positions.iter().map(to_glam_point).collect();
        parry3d::shape::SharedShape::convex_hull(&pts)
    }

    /// The settled pose as parry's pose type.
    pub fn parry_pose(&self) -> Pose {
        to_glam_pose(&self.world_from_object)
    }
}

/// A furnished room: floor `[0, W] x [0, D]` at `y = 0`, ceiling at `y = H`, +Y up.
#[derive(Debug, Clone)]
pub struct Room {
    /// `[W (x), H (y), D (z)]`, metres.
    pub size_m: [f64; 3],
    /// The furniture.
    pub objects: Vec<PlacedObject>,
    /// Appearance of floor, ceiling and walls.
    pub surfaces: [Appearance; 3],
    /// Textured materials of floor, ceiling and walls; `None` draws the procedural
    /// [`Room::surfaces`] appearance (every surface of a room without an asset library).
    pub surface_materials: [Option<Material>; 3],
    /// One texture repeat `[along u, along v]`, metres, of each surface material (see
    /// [`Room::surfaces_inward`]); unused without a material.
    pub surface_tile_m: [[f64; 2]; 3],
    /// The room type of a room built from an asset library; `None` for generic rooms.
    pub kind: Option<RoomType>,
}

/// Thickness of the wall, floor and ceiling slabs, metres.
pub const SLAB_M: f64 = 0.1;

impl Room {
    /// The room's six slabs (floor, ceiling, walls −x, +x, −z, +z) as meshes in the world,
    /// with the surface index (0 floor, 1 ceiling, 2 wall) of their appearance.
    pub fn shell(&self) -> Vec<(Mesh, usize)> {
        let [w, h, d] = self.size_m;
        let t = SLAB_M;
        let slab = |min: [f64; 3], max: [f64; 3]| {
            let mut m = Mesh::default();
            m.add_box(min, max);
            m
        };
        vec![
            (slab([-t, -t, -t], [w + t, 0.0, d + t]), 0),
            (slab([-t, h, -t], [w + t, h + t, d + t]), 1),
            (slab([-t, 0.0, -t], [0.0, h, d + t]), 2),
            (slab([w, 0.0, -t], [w + t, h, d + t]), 2),
            (slab([0.0, 0.0, -t], [w, h, 0.0]), 2),
            (slab([0.0, 0.0, d], [w, h, d + t]), 2),
        ]
    }

    /// The six inner surfaces (floor, ceiling, four walls) as single quads facing into the
    /// room, with their appearance index: what the renderer draws (one layer per pixel).
    ///
    /// A surface with a material ([`Room::surface_materials`]) also gets texture coordinates
    /// (metres divided by [`Room::surface_tile_m`], so one repeat per tile; wrapping) and the
    /// material: the floor and ceiling map `(x, z)`; a wall maps (distance along the wall, to
    /// the right as seen from inside the room; height), so wall textures are upright and not
    /// mirrored. Without a material the quads are plain, as they always were.
    pub fn surfaces_inward(&self) -> Vec<(Mesh, usize)> {
        let [w, h, d] = self.size_m;
        // `uv` maps a corner to its metres `(u, v)` on the surface.
        let quad = |c: [[f64; 3]; 4], surface: usize, uv: &dyn Fn([f64; 3]) -> [f64; 2]| {
            let mut m = Mesh {
                positions: c.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect(),
                triangles: vec![[0, 1, 2], [0, 2, 3]],
                ..Mesh::default()
            };
            if let Some(mat) = &self.surface_materials[surface] {
                let tile = self.surface_tile_m[surface];
                m.uvs = c
                    .iter()
                    .map(|p| {
                        let [u, v] = uv(*p);
                        [(u / tile[0]) as f32, (v / tile[1]) as f32]
                    })
                    .collect();
                m.triangle_materials = vec![0, 0];
                m.materials = vec![mat.clone()];
            }
            m
        };
        let flat = |p: [f64; 3]| [p[0], p[2]];
        vec![
            (
                quad(
                    [[0.0, 0.0, 0.0], [0.0, 0.0, d], [w, 0.0, d], [w, 0.0, 0.0]],
                    0,
                    &flat,
                ),
                0,
            ),
            (
                quad(
                    [[0.0, h, 0.0], [w, h, 0.0], [w, h, d], [0.0, h, d]],
                    1,
                    &flat,
                ),
                1,
            ),
            (
                quad(
                    [[0.0, 0.0, 0.0], [0.0, h, 0.0], [0.0, h, d], [0.0, 0.0, d]],
                    2,
                    &|p| [d - p[2], p[1]],
                ),
                2,
            ),
            (
                quad(
                    [[w, 0.0, 0.0], [w, 0.0, d], [w, h, d], [w, h, 0.0]],
                    2,
                    &|p| [p[2], p[1]],
                ),
                2,
            ),
            (
                quad(
                    [[0.0, 0.0, 0.0], [w, 0.0, 0.0], [w, h, 0.0], [0.0, h, 0.0]],
                    2,
                    &|p| [p[0], p[1]],
                ),
                2,
            ),
            (
                quad(
                    [[0.0, 0.0, d], [0.0, h, d], [w, h, d], [w, 0.0, d]],
                    2,
                    &|p| [w - p[0], p[1]],
                ),
                2,
            ),
        ]
    }

    /// Generates the generic furnished room of `library`'s models from a seed (what
    /// [`Room::generate`] builds when the library has no textured assets).
    pub fn generate_furnished(
        seed: u64,
        library: &FurnitureLibrary,
        config: &RoomConfig,
    ) -> Result<Room> {
        config.validate()?;
        if library.models.is_empty() {
            return Err(SynthError::Generation {
                reason: "the furniture library is empty".into(),
            });
        }
        let mut rng = SynthRng::derive(seed, 1);
        let w = rng.range(config.side_m[0], config.side_m[1]);
        let d = rng.range(config.side_m[0], config.side_m[1]);
        let h = rng.range(config.height_m[0], config.height_m[1]);
        let mut planner = Planner {
            w,
            d,
            items: Vec::new(),
            flat_bases: false,
        };

        let by_cat = |name: &str| {
            let c = Category::from_name(name).ok();
            library
                .models
                .iter()
                .filter(move |m| m.category.is_some() && m.category == c)
                .collect::<Vec<_>>()
        };
        let tables = by_cat("dining table");
        let chairs = by_cat("chair");
        let counters: Vec<&FurnitureModel> = library
            .models
            .iter()
            .filter(|m| m.support && m.placement == Placement::Wall)
            .collect();

        // 1. A dining set: a table and chairs facing it.
        if !tables.is_empty() && rng.chance(config.dining_set_probability) {
            let table = tables[rng.below(tables.len())];
            let size = sample_size(&mut rng, table);
            for _ in 0..30 {
                let yaw = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
                let margin = 0.5 * (size[0].hypot(size[1])) + 0.75;
                if 2.0 * margin >= w.min(d) {
                    break;
                }
                let (x, z) = (rng.range(margin, w - margin), rng.range(margin, d - margin));
                if planner.try_place(table, size, x, z, yaw) {
                    if !chairs.is_empty() {
                        let n = rng.int_in(2, if size[0] > 1.3 { 6 } else { 4 });
                        for k in 0..n {
                            let chair = chairs[rng.below(chairs.len())];
                            let cs = sample_size(&mut rng, chair);
                            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
                            let slot = (k / 2) as f64;
                            let per_side = n.div_ceil(2) as f64;
                            let lx = (slot + 0.5 - 0.5 * per_side) * (size[0] / per_side.max(1.0));
                            let lz = side * (0.5 * size[1] + 0.5 * cs[1] + 0.08);
                            let (s, c) = yaw.sin_cos();
                            let (cx, cz) = (x + c * lx + s * lz, z - s * lx + c * lz);
                            // Chair front (+Z) faces the table: yaw of the table, or flipped.
                            let chair_yaw = if side > 0.0 {
                                yaw + std::f64::consts::PI
                            } else {
                                yaw
                            } + rng.range(-0.3, 0.3);
                            planner.try_place(chair, cs, cx, cz, chair_yaw);
                        }
                    }
                    break;
                }
            }
        }
        // 2. A counter against a wall.
        if !counters.is_empty() && rng.chance(config.counter_probability) {
            let model = counters[rng.below(counters.len())];
            let size = sample_size(&mut rng, model);
            planner.place_against_wall(&mut rng, model, size);
        }
        // 3. Other floor objects, chairs most often.
        let floor_models: Vec<&FurnitureModel> = library
            .models
            .iter()
            .filter(|m| m.placement != Placement::OnSupport)
            .collect();
        let weights: Vec<f64> = floor_models.iter().map(|m| floor_weight(m)).collect();
        let target = ((w * d * config.floor_objects_per_m2).round() as usize)
            .clamp(3, config.max_floor_objects.max(3));
        let mut attempts = 0;
        while planner.items.len() < target && attempts < 4 * target && !floor_models.is_empty() {
            attempts += 1;
            let model = floor_models[rng.weighted(&weights)];
            let size = sample_size(&mut rng, model);
            if model.placement == Placement::Wall {
                planner.place_against_wall(&mut rng, model, size);
            } else {
                for _ in 0..20 {
                    let r = 0.5 * size[0].hypot(size[1]) + 0.05;
                    if 2.0 * r >= w.min(d) {
                        break;
                    }
                    let (x, z) = (rng.range(r, w - r), rng.range(r, d - r));
                    let yaw = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
                    if planner.try_place(model, size, x, z, yaw) {
                        break;
                    }
                }
            }
        }
        // 4. Small objects on every support.
        let small: Vec<&FurnitureModel> = library
            .models
            .iter()
            .filter(|m| m.placement == Placement::OnSupport)
            .collect();
        let small_w: Vec<f64> = small.iter().map(|m| small_weight(m)).collect();
        let n_floor = planner.items.len();
        for support in 0..n_floor {
            if !planner.items[support].model.support || small.is_empty() {
                continue;
            }
            let (sx, sz, syaw) = (
                planner.items[support].x,
                planner.items[support].z,
                planner.items[support].yaw,
            );
            let ssize = planner.items[support].size;
            let top = planner.items[support].mesh_top;
            let n = rng.int_in(config.small_per_support[0], config.small_per_support[1]);
            let mut placed_here: Vec<[f64; 4]> = Vec::new();
            for _ in 0..n {
                let model = small[rng.weighted(&small_w)];
                let size = sample_size(&mut rng, model);
                for attempt in 0..15 {
                    // Random yaw; items that do not fit turned freely are aligned with the
                    // support (front +Z facing the support's front), as a TV on a counter is.
                    let aligned =
                        attempt >= 8 || size[0].hypot(size[1]) > 0.9 * ssize[1].min(ssize[0]);
                    let yaw_local = if aligned {
                        rng.range(-0.12, 0.12)
                    } else {
                        rng.range(-std::f64::consts::PI, std::f64::consts::PI)
                    };
                    let (ys, yc) = yaw_local.sin_cos();
                    let ax = 0.5 * (yc.abs() * size[0] + ys.abs() * size[1]);
                    let az = 0.5 * (ys.abs() * size[0] + yc.abs() * size[1]);
                    let (hx, hz) = (0.5 * ssize[0] - ax - 0.02, 0.5 * ssize[1] - az - 0.02);
                    if hx <= 0.0 || hz <= 0.0 {
                        continue;
                    }
                    let (lx, lz) = (rng.range(-hx, hx), rng.range(-hz, hz));
                    let rect = [lx - ax, lz - az, lx + ax, lz + az];
                    if placed_here.iter().any(|o| {
                        rect[0] < o[2] && o[0] < rect[2] && rect[1] < o[3] && o[1] < rect[3]
                    }) {
                        continue;
                    }
                    placed_here.push(rect);
                    let (s, c) = syaw.sin_cos();
                    let (x, z) = (sx + c * lx + s * lz, sz - s * lx + c * lz);
                    planner.push(model, size, x, z, syaw + yaw_local, top);
                    break;
                }
            }
        }

        let mut objects = planner.settle(config, &mut rng, [w, h, d])?;
        for (i, o) in objects.iter_mut().enumerate() {
            o.id = i as u32;
        }
        let mut srng = SynthRng::derive(seed, 2);
        let [floor, ceiling, wall] = procedural_surfaces(&mut srng);
        Ok(Room {
            size_m: [w, h, d],
            objects,
            surfaces: [floor, ceiling, wall],
            surface_materials: [None, None, None],
            surface_tile_m: [[1.0; 2]; 3],
            kind: None,
        })
    }
}

fn floor_weight(m: &FurnitureModel) -> f64 {
    match m.category.map(|c| c.name()) {
        Some("chair") => 3.0,
        Some("potted plant") => 1.0,
        Some("couch") => 0.8,
        Some("suitcase") => 0.5,
        Some("refrigerator") | Some("oven") | Some("sink") | Some("bed") => 0.4,
        Some("toilet") => 0.25,
        Some("dining table") => 0.3,
        None => 0.3,
        _ => 1.0,
    }
}

fn small_weight(m: &FurnitureModel) -> f64 {
    match m.category.map(|c| c.name()) {
        Some("cup") => 1.5,
        Some("bottle") | Some("book") => 1.2,
        Some("bowl") => 1.0,
        Some("laptop") | Some("vase") | Some("remote") => 0.8,
        Some("tv") | Some("clock") | Some("microwave") => 0.6,
        Some("keyboard") | Some("mouse") => 0.5,
        _ => 1.0,
    }
}

pub(crate) fn jitter_colour(rng: &mut SynthRng, base: [f32; 3]) -> [f32; 3] {
    let k = rng.range(0.85, 1.15) as f32;
    base.map(|c| (c * k * rng.range(0.92, 1.08) as f32).clamp(0.02, 1.0))
}

pub(crate) fn category_colour(rng: &mut SynthRng, m: &FurnitureModel) -> Appearance {
    let (base, pattern, scale): ([f32; 3], Pattern, f32) = match m.category.map(|c| c.name()) {
        Some("chair") | Some("dining table") => ([0.45, 0.3, 0.18], Pattern::Stripes, 0.05),
        Some("couch") | Some("bed") => ([0.3, 0.38, 0.55], Pattern::Checker, 0.08),
        Some("refrigerator") | Some("toilet") | Some("sink") => {
            ([0.92, 0.92, 0.9], Pattern::Plain, 1.0)
        }
        Some("oven") | Some("microwave") => ([0.25, 0.25, 0.27], Pattern::Checker, 0.04),
        Some("tv") | Some("laptop") | Some("keyboard") | Some("mouse") | Some("remote") => {
            ([0.1, 0.1, 0.12], Pattern::Noise, 0.02)
        }
        Some("potted plant") => ([0.2, 0.5, 0.2], Pattern::Noise, 0.05),
        Some("book") => ([0.7, 0.15, 0.12], Pattern::Stripes, 0.01),
        Some("bottle") => ([0.15, 0.45, 0.3], Pattern::Plain, 1.0),
        Some("suitcase") => ([0.55, 0.1, 0.1], Pattern::Stripes, 0.06),
        Some(_) => ([0.8, 0.7, 0.5], Pattern::Checker, 0.03),
        None => ([0.65, 0.62, 0.58], Pattern::Noise, 0.2),
    };
    // A random hue shift per instance so two chairs are not identical.
    let mut colour = jitter_colour(rng, base);
    if rng.chance(0.3) {
        colour = [
            rng.range(0.1, 0.9) as f32,
            rng.range(0.1, 0.9) as f32,
            rng.range(0.1, 0.9) as f32,
        ];
    }
    let pattern = if rng.chance(0.2) {
        Pattern::Checker
    } else {
        pattern
    };
    Appearance {
        colour,
        pattern,
        pattern_scale_m: scale * rng.range(0.7, 1.4) as f32,
    }
}

/// A size `[w, d, h]` drawn from the model's distribution.
pub(crate) fn sample_size(rng: &mut SynthRng, m: &FurnitureModel) -> [f64; 3] {
    let s = &m.size;
    [0, 1, 2].map(|i| rng.normal_clamped(s.mean_m[i], s.sd_m[i]))
}

pub(crate) struct PlanItem<'a> {
    pub(crate) model: &'a FurnitureModel,
    pub(crate) size: [f64; 3],
    pub(crate) x: f64,
    pub(crate) z: f64,
    pub(crate) yaw: f64,
    pub(crate) base_y: f64,
    pub(crate) mesh_top: f64,
    pub(crate) mesh: Arc<Mesh>,
    pub(crate) on_floor: bool,
    /// Mounted (a wall clock): kept exactly where planned, a fixed body in the physics.
    pub(crate) fixed: bool,
}

pub(crate) struct Planner<'a> {
    pub(crate) w: f64,
    pub(crate) d: f64,
    pub(crate) items: Vec<PlanItem<'a>>,
    /// Asset-room physics: items on supports collide as their bounding boxes (scanned bowls
    /// and mice have rounded, many-faceted bottoms that rock), fixed items (supports, mounted
    /// objects) as their triangle meshes, floor items as hulls with a four-cornered base.
    /// Off for generic rooms (their physics is pinned by the tests).
    pub(crate) flat_bases: bool,
}

impl PlanItem<'_> {
    /// The pose as planned (no drop): what a mounted item keeps.
    fn planned_pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.base_y, self.z),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.yaw),
        )
    }
}

impl<'a> Planner<'a> {
    pub(crate) fn footprint(size: [f64; 3], x: f64, z: f64, yaw: f64) -> [f64; 4] {
        let (s, c) = yaw.sin_cos();
        let hx = 0.5 * (c.abs() * size[0] + s.abs() * size[1]);
        let hz = 0.5 * (s.abs() * size[0] + c.abs() * size[1]);
        [x - hx, z - hz, x + hx, z + hz]
    }

    pub(crate) fn try_place(
        &mut self,
        model: &'a FurnitureModel,
        size: [f64; 3],
        x: f64,
        z: f64,
        yaw: f64,
    ) -> bool {
        let f = Self::footprint(size, x, z, yaw);
        let gap = 0.03;
        if f[0] < gap || f[1] < gap || f[2] > self.w - gap || f[3] > self.d - gap {
            return false;
        }
        for o in self.items.iter().filter(|o| o.on_floor) {
            let g = Self::footprint(o.size, o.x, o.z, o.yaw);
            if f[0] < g[2] + gap && g[0] < f[2] + gap && f[1] < g[3] + gap && g[1] < f[3] + gap {
                return false;
            }
        }
        self.push(model, size, x, z, yaw, 0.0);
        true
    }

    pub(crate) fn place_against_wall(
        &mut self,
        rng: &mut SynthRng,
        model: &'a FurnitureModel,
        size: [f64; 3],
    ) -> bool {
        for _ in 0..20 {
            let wall = rng.below(4);
            let half_w = 0.5 * size[0];
            let off = 0.5 * size[1] + 0.04;
            let jitter = rng.range(-0.05, 0.05);
            // The object's back (−Z) against the wall, its front facing into the room.
            let (x, z, yaw) = match wall {
                0 => (
                    rng.range(half_w + 0.05, (self.w - half_w - 0.05).max(half_w + 0.05)),
                    off,
                    0.0,
                ),
                1 => (
                    rng.range(half_w + 0.05, (self.w - half_w - 0.05).max(half_w + 0.05)),
                    self.d - off,
                    std::f64::consts::PI,
                ),
                2 => (
                    off,
                    rng.range(half_w + 0.05, (self.d - half_w - 0.05).max(half_w + 0.05)),
                    std::f64::consts::FRAC_PI_2,
                ),
                _ => (
                    self.w - off,
                    rng.range(half_w + 0.05, (self.d - half_w - 0.05).max(half_w + 0.05)),
                    -std::f64::consts::FRAC_PI_2,
                ),
            };
            if self.try_place(model, size, x, z, yaw + jitter) {
                return true;
            }
        }
        false
    }

    pub(crate) fn push(
        &mut self,
        model: &'a FurnitureModel,
        size: [f64; 3],
        x: f64,
        z: f64,
        yaw: f64,
        base_y: f64,
    ) {
        let ms = model.mesh.size();
        let scale = [
            size[0] / ms[0].max(1e-9),
            size[2] / ms[1].max(1e-9),
            size[1] / ms[2].max(1e-9),
        ];
        let mesh = Arc::new(model.mesh.scaled(scale).grounded());
        let mesh_top = mesh.bounds().map_or(size[2], |(_, hi)| hi.y);
        self.items.push(PlanItem {
            model,
            size,
            x,
            z,
            yaw,
            base_y,
            mesh_top,
            mesh,
            on_floor: base_y == 0.0,
            fixed: false,
        });
    }

    /// Drops every item by `drop_height_m` and runs the physics for `settle_steps` steps.
    pub(crate) fn settle(
        self,
        config: &RoomConfig,
        rng: &mut SynthRng,
        room: [f64; 3],
    ) -> Result<Vec<PlacedObject>> {
        let [w, h, d] = room;
        let mut world = PhysicsWorld::new();
        let t = SLAB_M as f32;
        let fixed = |world: &mut PhysicsWorld, centre: [f64; 3], half: [f64; 3]| {
            let body = RigidBodyBuilder::fixed().translation(Vector::new(
                centre[0] as f32,
                centre[1] as f32,
                centre[2] as f32,
            ));
            let col = ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                .friction(0.8);
            world.insert(body, col);
        };
        let tt = t as f64;
        fixed(
            &mut world,
            [0.5 * w, -0.5 * tt, 0.5 * d],
            [0.5 * w + tt, 0.5 * tt, 0.5 * d + tt],
        );
        fixed(
            &mut world,
            [-0.5 * tt, 0.5 * h, 0.5 * d],
            [0.5 * tt, 0.5 * h, 0.5 * d + tt],
        );
        fixed(
            &mut world,
            [w + 0.5 * tt, 0.5 * h, 0.5 * d],
            [0.5 * tt, 0.5 * h, 0.5 * d + tt],
        );
        fixed(
            &mut world,
            [0.5 * w, 0.5 * h, -0.5 * tt],
            [0.5 * w + tt, 0.5 * h, 0.5 * tt],
        );
        fixed(
            &mut world,
            [0.5 * w, 0.5 * h, d + 0.5 * tt],
            [0.5 * w + tt, 0.5 * h, 0.5 * tt],
        );
        let mut handles = Vec::with_capacity(self.items.len());
        for it in &self.items {
            let mut pts: Vec<Vector> = it.mesh.positions.iter().map(to_glam_point).collect();
            if self.flat_bases
                && it.on_floor
                && !it.fixed
                && let Some((lo, hi)) = it.mesh.bounds()
            {
                // A four-cornered base: parry's polyhedral contacts use at most 4 vertices of
                // a face, and an asset's many-sided bottom face sank into the floor. The
                // points of the lowest centimetre give way to the bounds' bottom rectangle.
                pts.retain(|p| p.y as f64 > lo.y + 0.01);
                for (x, z) in [(lo.x, lo.z), (hi.x, lo.z), (hi.x, hi.z), (lo.x, hi.z)] {
                    pts.push(to_glam_point(&Point3::new(x, lo.y, z)));
                }
            }
            let collider = match it.mesh.bounds() {
                // Small objects of asset rooms: their bounding box. Scanned bowls and mice
                // have rounded, many-faceted bottoms that rock and sink into a table's hull;
                // a box stands flat and encloses the mesh.
                Some((lo, hi)) if self.flat_bases && !it.on_floor && !it.fixed => {
                    let c = nalgebra::center(&lo, &hi);
                    let half = 0.5 * (hi - lo);
                    ColliderBuilder::cuboid(
                        (half.x as f32).max(1e-3),
                        (half.y as f32).max(1e-3),
                        (half.z as f32).max(1e-3),
                    )
                    .translation(to_glam_point(&c))
                }
                // Fixed items of asset rooms (supports, mounted objects): their triangles.
                // parry's polyhedral contacts use at most 4 vertices of a face, so small
                // objects on a round table's many-sided hull top sink through it.
                _ if self.flat_bases && it.fixed => {
                    ColliderBuilder::trimesh(pts.clone(), it.mesh.triangles.clone()).map_err(
                        |e| SynthError::Generation {
                            reason: format!("{}: trimesh collider: {e}", it.model.name),
                        },
                    )?
                }
                _ => ColliderBuilder::convex_hull(&pts).ok_or_else(|| SynthError::Generation {
                    reason: format!("{}: no convex hull", it.model.name),
                })?,
            }
            .friction(0.8)
            .restitution(0.0);
            let collider = collider.density(if it.on_floor { 300.0 } else { 600.0 });
            if it.fixed {
                let body = RigidBodyBuilder::fixed().pose(to_glam_pose(&it.planned_pose()));
                handles.push(world.insert(body, collider).0);
                continue;
            }
            let pose = Pose::from_parts(
                Vector::new(
                    it.x as f32,
                    (it.base_y + config.drop_height_m) as f32,
                    it.z as f32,
                ),
                Rotation::from_rotation_y(it.yaw as f32),
            );
            let body = RigidBodyBuilder::dynamic()
                .pose(pose)
                .angular_damping(2.0)
                .linear_damping(0.5);
            handles.push(world.insert(body, collider).0);
        }
        for _ in 0..config.settle_steps {
            world.step();
        }
        let mut out = Vec::with_capacity(self.items.len());
        for (it, handle) in self.items.iter().zip(handles) {
            let body = world
                .bodies
                .get(handle)
                .ok_or_else(|| SynthError::Generation {
                    reason: "lost a rigid body".into(),
                })?;
            let pose = if it.fixed {
                it.planned_pose()
            } else {
                from_glam_pose(body.position())
            };
            out.push(PlacedObject {
                id: 0,
                name: it.model.name.clone(),
                category: it.model.category,
                mesh: it.mesh.clone(),
                world_from_object: pose,
                extent_m: it.size,
                support: it.model.support,
                appearance: category_colour(rng, it.model),
            });
        }
        Ok(out)
    }
}

// ---- the glam ↔ nalgebra boundary ----

/// nalgebra point (f64) → glam vector (f32).
pub(crate) fn to_glam_point(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// nalgebra vector (f64) → glam vector (f32).
pub(crate) fn to_glam_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// nalgebra isometry → glam pose.
pub(crate) fn to_glam_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        to_glam_vector(&iso.translation.vector),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// glam pose → nalgebra isometry.
pub(crate) fn from_glam_pose(pose: &Pose) -> Isometry3<f64> {
    let (t, r) = (pose.translation, pose.rotation);
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

/// The procedural floor, ceiling and wall appearances of a room (striped wood, plain white,
/// noisy plaster, colours jittered from `rng`), in that order.
pub(crate) fn procedural_surfaces(rng: &mut SynthRng) -> [Appearance; 3] {
    let floor = Appearance {
        colour: jitter_colour(rng, [0.55, 0.4, 0.28]),
        pattern: Pattern::Stripes,
        pattern_scale_m: 0.15,
    };
    let ceiling = Appearance {
        colour: [0.9, 0.9, 0.88],
        pattern: Pattern::Plain,
        pattern_scale_m: 1.0,
    };
    let wall = Appearance {
        colour: jitter_colour(rng, [0.8, 0.78, 0.72]),
        pattern: Pattern::Noise,
        pattern_scale_m: 0.5,
    };
    [floor, ceiling, wall]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Largest accepted interpenetration between settled objects, metres (rapier's allowed
    /// linear error is 1 mm; contacts under load sink a little more).
    const PENETRATION_TOLERANCE_M: f32 = 0.005;
    /// Largest gap between an object and what it rests on.
    const REST_TOLERANCE_M: f32 = 0.01;

    pub(crate) fn world_min_max_y(o: &PlacedObject) -> (f64, f64) {
        o.mesh
            .positions
            .iter()
            .map(|p| (o.world_from_object * p).y)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            })
    }

    pub(crate) fn check_room(room: &Room) {
        check_room_except(room, &|_| false);
    }

    /// [`check_room`], with `mounted` objects (wall clocks) exempt from the resting check.
    pub(crate) fn check_room_except(room: &Room, mounted: &dyn Fn(&PlacedObject) -> bool) {
        let hulls: Vec<_> = room.objects.iter().map(|o| o.hull().unwrap()).collect();
        for i in 0..room.objects.len() {
            for j in (i + 1)..room.objects.len() {
                let (a, b) = (&room.objects[i], &room.objects[j]);
                let c = parry3d::query::contact(
                    &a.parry_pose(),
                    hulls[i].as_ref(),
                    &b.parry_pose(),
                    hulls[j].as_ref(),
                    0.0,
                )
                .unwrap();
                if let Some(c) = c {
                    assert!(
                        c.dist > -PENETRATION_TOLERANCE_M,
                        "{} and {} interpenetrate by {} m",
                        a.name,
                        b.name,
                        -c.dist
                    );
                }
            }
        }
        for (i, o) in room.objects.iter().enumerate() {
            let (lo, _) = world_min_max_y(o);
            if lo.abs() < REST_TOLERANCE_M as f64 || mounted(o) {
                continue;
            }
            assert!(lo > 0.0, "{} sinks into the floor ({lo})", o.name);
            let supported = room.objects.iter().enumerate().any(|(j, s)| {
                j != i
                    && world_min_max_y(s).1 <= lo + REST_TOLERANCE_M as f64
                    && parry3d::query::distance(
                        &o.parry_pose(),
                        hulls[i].as_ref(),
                        &s.parry_pose(),
                        hulls[j].as_ref(),
                    )
                    .unwrap()
                    .distance
                        < REST_TOLERANCE_M
            });
            assert!(supported, "{} floats at y = {lo}", o.name);
        }
        // Inside the room.
        for o in &room.objects {
            let c = o.centre();
            assert!(
                c.x > 0.0 && c.x < room.size_m[0] && c.z > 0.0 && c.z < room.size_m[2],
                "{} left the room",
                o.name
            );
        }
    }

    #[test]
    fn settled_rooms_have_no_interpenetration_and_everything_rests() {
        let lib = FurnitureLibrary::builtin();
        let config = RoomConfig::default();
        let mut n_on_support = 0;
        for seed in 0..3 {
            let room = Room::generate(seed, &lib, &config).unwrap();
            assert!(
                room.size_m[0] >= 3.0
                    && room.size_m[0] <= 9.0
                    && room.size_m[2] >= 3.0
                    && room.size_m[2] <= 9.0
            );
            assert!(room.objects.len() >= 5, "{}", room.objects.len());
            n_on_support += room
                .objects
                .iter()
                .filter(|o| world_min_max_y(o).0 > 0.3)
                .count();
            check_room(&room);
        }
        assert!(
            n_on_support > 0,
            "no small object ended on a table or counter"
        );
    }

    #[test]
    fn generation_is_deterministic() {
        let lib = FurnitureLibrary::builtin();
        let a = Room::generate(5, &lib, &RoomConfig::default()).unwrap();
        let b = Room::generate(5, &lib, &RoomConfig::default()).unwrap();
        assert_eq!(a.objects.len(), b.objects.len());
        for (x, y) in a.objects.iter().zip(&b.objects) {
            assert_eq!(x.world_from_object, y.world_from_object);
        }
    }

    #[test]
    fn glam_boundary_round_trips() {
        let iso = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let back = from_glam_pose(&to_glam_pose(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
    }

    #[test]
    fn bad_config_is_rejected() {
        let c = RoomConfig {
            side_m: [5.0, 4.0],
            ..RoomConfig::default()
        };
        assert!(matches!(c.validate(), Err(SynthError::Config { .. })));
    }
}
