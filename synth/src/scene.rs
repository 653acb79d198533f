//! The scene the rasteriser and the RGB pass draw: the room's meshes in world coordinates
//! with their appearance, materials and bounds ([`Scene`], [`SceneMesh`]), the near plane,
//! and the procedural texture patterns.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::render::texture::{SceneMaterial, floor};
use crate::room::{Appearance, Pattern, Room};

/// Near clipping distance, metres.
pub const NEAR_M: f32 = 0.05;

/// One mesh of a scene, in world coordinates.
#[derive(Debug, Clone)]
pub struct SceneMesh {
    /// Vertex positions, world.
    pub positions: Vec<Point3<f32>>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Unit face normals, world (zero for degenerate triangles).
    pub normals: Vec<Vector3<f32>>,
    /// The placed object this mesh is (`None` for walls, floor, ceiling).
    pub object: Option<u32>,
    /// Appearance.
    pub appearance: Appearance,
    /// World → texture frame (the object frame; identity for the room shell).
    pub texture_from_world: Isometry3<f32>,
    /// Bounding sphere centre, world.
    pub centre: Point3<f32>,
    /// Bounding sphere radius.
    pub radius: f32,
    /// Texture coordinates and materials of a textured mesh (`None`: drawn with
    /// `appearance`).
    pub surface: Option<SurfaceMaterials>,
}

/// The textured side of a [`SceneMesh`] (from [`crate::mesh::Mesh`]'s `uvs`,
/// `triangle_materials` and `materials`).
#[derive(Debug, Clone)]
pub struct SurfaceMaterials {
    /// Per-vertex texture coordinates (OBJ convention, wrapping).
    pub uvs: Vec<[f32; 2]>,
    /// Per-triangle index into `materials`.
    pub triangle_materials: Vec<u32>,
    /// The materials, with their mip pyramids.
    pub materials: Arc<[SceneMaterial]>,
    /// Whether any material has an alpha cut-out (only then does the id pass test texels).
    pub has_cutout: bool,
}

impl SurfaceMaterials {
    /// The textured side of `mesh`, or `None` for a plain mesh (no materials) or one whose
    /// `uvs` / `triangle_materials` do not match its vertices / triangles.
    pub fn of_mesh(mesh: &crate::mesh::Mesh) -> Option<SurfaceMaterials> {
        if mesh.materials.is_empty()
            || mesh.uvs.len() != mesh.positions.len()
            || mesh.triangle_materials.len() != mesh.triangles.len()
        {
            return None;
        }
        let materials: Arc<[SceneMaterial]> = mesh
            .materials
            .iter()
            .map(|m| SceneMaterial::new(m.clone()))
            .collect();
        let has_cutout = materials.iter().any(|m| m.cutout().is_some());
        Some(SurfaceMaterials {
            uvs: mesh.uvs.clone(),
            triangle_materials: mesh.triangle_materials.clone(),
            materials,
            has_cutout,
        })
    }

    /// The material of triangle `ti`.
    #[inline]
    pub fn material(&self, ti: usize) -> Option<&SceneMaterial> {
        let m = *self.triangle_materials.get(ti)? as usize;
        self.materials.get(m)
    }
}

/// Everything the rasteriser draws: the room shell and its objects.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Meshes; the id buffer stores `index + 1` (0 = nothing).
    pub meshes: Vec<SceneMesh>,
}

impl Scene {
    /// The scene of a room: objects first (mesh index = object id), then the six shell slabs.
    pub fn from_room(room: &Room) -> Scene {
        let mut meshes = Vec::with_capacity(room.objects.len() + 6);
        for o in &room.objects {
            let pose = o.world_from_object.cast::<f32>();
            let positions: Vec<Point3<f32>> = o
                .mesh
                .positions
                .iter()
                .map(|p| pose * p.cast::<f32>())
                .collect();
            let mut mesh = SceneMesh::new(
                positions,
                o.mesh.triangles.clone(),
                Some(o.id),
                o.appearance,
                pose.inverse(),
            );
            mesh.surface = SurfaceMaterials::of_mesh(&o.mesh);
            meshes.push(mesh);
        }
        for (m, surface) in room.surfaces_inward() {
            let positions = m.positions.iter().map(|p| p.cast::<f32>()).collect();
            let mut mesh = SceneMesh::new(
                positions,
                m.triangles.clone(),
                None,
                room.surfaces[surface],
                Isometry3::identity(),
            );
            // Textured room shells: `Room::surfaces_inward` emits UVs and a material on the
            // quads when the room has a surface material, which this picks up.
            mesh.surface = SurfaceMaterials::of_mesh(&m);
            meshes.push(mesh);
        }
        Scene { meshes }
    }
}

impl SceneMesh {
    /// A mesh from world positions and triangles (face normals and bounds computed).
    pub fn new(
        positions: Vec<Point3<f32>>,
        triangles: Vec<[u32; 3]>,
        object: Option<u32>,
        appearance: Appearance,
        texture_from_world: Isometry3<f32>,
    ) -> Self {
        let normals = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                (b - a)
                    .cross(&(c - a))
                    .try_normalize(1e-12)
                    .unwrap_or_else(Vector3::zeros)
            })
            .collect();
        let (mut lo, mut hi) = (
            Point3::new(f32::MAX, f32::MAX, f32::MAX),
            Point3::new(f32::MIN, f32::MIN, f32::MIN),
        );
        for p in &positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        let centre = nalgebra::center(&lo, &hi);
        let radius = positions
            .iter()
            .map(|p| (p - centre).norm())
            .fold(0.0, f32::max);
        SceneMesh {
            positions,
            triangles,
            normals,
            object,
            appearance,
            texture_from_world,
            centre,
            radius,
            surface: None,
        }
    }
}

/// The texture factor in `[0.6, 1.0]` at texture-frame point `q`.
pub(crate) fn pattern(kind: Pattern, scale: f32, q: &Point3<f32>) -> f32 {
    let s = 1.0 / scale.max(1e-4);
    match kind {
        Pattern::Plain => 1.0,
        Pattern::Checker => {
            let k = floor(q.x * s) as i64 + floor(q.y * s) as i64 + floor(q.z * s) as i64;
            if k.rem_euclid(2) == 0 { 1.0 } else { 0.72 }
        }
        Pattern::Stripes => {
            0.8 + 0.2
                * ((q.x * s * std::f32::consts::TAU).sin() * 0.5
                    + 0.5
                    + 0.3 * (q.z * s * 7.3).sin())
                .min(1.0)
        }
        Pattern::Noise => 0.75 + 0.25 * value_noise(q.x * s, q.y * s, q.z * s),
    }
}

/// Deterministic 3D value noise in `[0, 1]` (trilinear over a hashed lattice).
fn value_noise(x: f32, y: f32, z: f32) -> f32 {
    let (xi, yi, zi) = (floor(x), floor(y), floor(z));
    let (fx, fy, fz) = (x - xi, y - yi, z - zi);
    // A cheap 32-bit integer hash of the lattice point (Wang-style avalanche).
    let hash = |i: i64, j: i64, k: i64| {
        let mut h = (i as u32).wrapping_mul(0x8DA6_B343)
            ^ (j as u32).wrapping_mul(0xD816_3841)
            ^ (k as u32).wrapping_mul(0xCB1A_B31F);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2C1B_3C6D);
        h ^= h >> 12;
        (h >> 8) as f32 / (1u32 << 24) as f32
    };
    let (i, j, k) = (xi as i64, yi as i64, zi as i64);
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c00 = lerp(hash(i, j, k), hash(i + 1, j, k), fx);
    let c10 = lerp(hash(i, j + 1, k), hash(i + 1, j + 1, k), fx);
    let c01 = lerp(hash(i, j, k + 1), hash(i + 1, j, k + 1), fx);
    let c11 = lerp(hash(i, j + 1, k + 1), hash(i + 1, j + 1, k + 1), fx);
    lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz)
}
