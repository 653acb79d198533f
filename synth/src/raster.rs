//! A deterministic z-buffer rasteriser (CPU, single-threaded per image): depth, instance ids,
//! per-object unoccluded coverage and truncation in one cheap pass (one sample per pixel:
//! ground truth and depth maps), and the RGB pass [`Renderer::rgb`] (textures, lights,
//! shadows, anti-aliasing and a camera model: [`crate::render`]).
//!
//! Alpha cut-outs: on meshes whose materials have an `alpha_cutoff`, pixels whose texel is
//! cut out ([`crate::render::texture::cutout_keeps`], the test the RGB pass uses too) are not
//! drawn, not counted in the coverage and do not make a silhouette truncated; meshes without
//! such materials take exactly the old path.
//!
//! Sampling: a pixel `(px, py)` is covered when its centre `(px + 0.5, py + 0.5)` lies inside
//! or on the projected triangle (DESIGN §3's pixel convention). Depth is the camera-frame z,
//! interpolated perspective-correctly (1/z is affine in screen space). Triangles are clipped
//! against the near plane [`NEAR_M`] and drawn double-sided (user meshes have any winding).

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};

use ardet_core::Intrinsics;

use crate::render::texture::{SceneMaterial, floor};
use crate::render::vis::Cutout;
use crate::render::{FrameInfo, RgbState, ShadingConfig};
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

    /// The alpha cut-out of triangle `ti`, if its material has one.
    #[inline]
    pub(crate) fn cutout(&self, ti: usize) -> Option<Cutout<'_>> {
        let s = self.surface.as_ref().filter(|s| s.has_cutout)?;
        let (tex, cutoff) = s.material(ti)?.cutout()?;
        let t = self.triangles[ti];
        Some(Cutout {
            uv: t.map(|i| s.uvs[i as usize]),
            tex,
            cutoff,
        })
    }
}

/// Render targets, reused across frames (no allocation per frame once sized).
#[derive(Debug, Clone, Default)]
pub struct Renderer {
    width: u32,
    height: u32,
    /// Inverse camera-frame depth `1/z` per pixel, 1/metres (0 where nothing was drawn): the
    /// z-test compares `1/z`, which is affine in screen space, so no division per pixel.
    pub inv_depth: Vec<f32>,
    /// Mesh index + 1 per pixel (0 = nothing).
    pub ids: Vec<u32>,
    /// Lambert shade per pixel (only with shading on; kept for callers, no longer used by
    /// [`Renderer::rgb`]).
    pub shade: Vec<f32>,
    /// Per mesh: pixels its silhouette covers in the image, ignoring occlusion.
    pub coverage: Vec<u32>,
    /// Per mesh: whether its silhouette leaves the image (or crosses the near plane).
    pub truncated: Vec<bool>,
    stamp: Vec<u32>,
    stamp_gen: u32,
    cam: Vec<Point3<f32>>,
    /// Per pixel: whether it may be drawn (see [`Renderer::render_within`]).
    valid: Vec<bool>,
    /// Scratch and caches of the RGB pass.
    rgb_state: RgbState,
}

/// Per-view camera data for the inner loops.
#[derive(Clone, Copy)]
struct View {
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    w: f32,
    h: f32,
}

impl Renderer {
    /// Camera-frame depth of pixel index `p` (`y · width + x`), metres; infinite where
    /// nothing was drawn.
    pub fn depth(&self, p: usize) -> f32 {
        let w = self.inv_depth.get(p).copied().unwrap_or(0.0);
        if w > 0.0 { 1.0 / w } else { f32::INFINITY }
    }

    /// Image width of the last render.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height of the last render.
    pub fn height(&self) -> u32 {
        self.height
    }

    fn resize(&mut self, width: u32, height: u32, n_meshes: usize) {
        let n = width as usize * height as usize;
        self.width = width;
        self.height = height;
        self.inv_depth.clear();
        self.inv_depth.resize(n, 0.0);
        self.ids.clear();
        self.ids.resize(n, 0);
        self.shade.clear();
        self.shade.resize(n, 0.0);
        if self.stamp.len() != n {
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.stamp_gen = 0;
        }
        self.coverage.clear();
        self.coverage.resize(n_meshes, 0);
        self.truncated.clear();
        self.truncated.resize(n_meshes, false);
    }

    /// Draws `scene` seen by a camera with intrinsics `k` (its size is the image size) at
    /// `world_from_camera`. With `shade`, also fills [`Renderer::shade`] (a per-pixel
    /// Lambert term; [`Renderer::rgb`] does not need it).
    pub fn render(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        shade: bool,
    ) {
        self.resize(k.width, k.height, scene.meshes.len());
        // Every pixel may be drawn.
        self.valid.clear();
        self.valid
            .resize(k.width as usize * k.height as usize, true);
        self.draw_scene(scene, k, world_from_camera, shade);
    }

    /// Like [`Renderer::render`], but only pixels whose centre maps (through
    /// `original_from_view`) inside a `width x height` original image are drawn: the upright
    /// view of a rotated original, whose canvas corners the original camera never saw.
    /// Silhouettes that reach the excluded region count as truncated.
    pub fn render_within(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        original_from_view: &nalgebra::Affine2<f64>,
        original_size: (u32, u32),
    ) {
        self.resize(k.width, k.height, scene.meshes.len());
        let n = k.width as usize * k.height as usize;
        self.valid.clear();
        self.valid.reserve(n);
        let (w0, h0) = (original_size.0 as f64, original_size.1 as f64);
        let m = original_from_view.matrix();
        let (step_x, step_y) = (m[(0, 0)], m[(1, 0)]);
        for py in 0..k.height {
            let q0 =
                original_from_view.transform_point(&nalgebra::Point2::new(0.5, py as f64 + 0.5));
            for px in 0..k.width {
                let (qx, qy) = (q0.x + px as f64 * step_x, q0.y + px as f64 * step_y);
                self.valid
                    .push(qx >= 0.0 && qy >= 0.0 && qx < w0 && qy < h0);
            }
        }
        self.draw_scene(scene, k, world_from_camera, false);
    }

    fn draw_scene(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        shade: bool,
    ) {
        let camera_from_world = world_from_camera.inverse().cast::<f32>();
        let eye = world_from_camera.translation.vector.cast::<f32>();
        let view = View {
            fx: k.fx as f32,
            fy: k.fy as f32,
            cx: k.cx as f32,
            cy: k.cy as f32,
            w: k.width as f32,
            h: k.height as f32,
        };
        // Side planes of the frustum (inside: n·p ≥ 0), for sphere culling.
        let planes = [
            Vector3::new(view.fx, 0.0, view.cx),
            Vector3::new(-view.fx, 0.0, view.w - view.cx),
            Vector3::new(0.0, view.fy, view.cy),
            Vector3::new(0.0, -view.fy, view.h - view.cy),
        ]
        .map(|n| n / n.norm());
        // Unit key light from above and in front: (0.3, 1.0, 0.45) / ‖·‖.
        let light =
            Vector3::new(0.3f32, 1.0, 0.45) * (1.0 / (0.3f32 * 0.3 + 1.0 + 0.45 * 0.45).sqrt());
        let mut cam = std::mem::take(&mut self.cam);
        for (mi, mesh) in scene.meshes.iter().enumerate() {
            let c = camera_from_world * mesh.centre;
            if c.z + mesh.radius < NEAR_M || planes.iter().any(|n| n.dot(&c.coords) < -mesh.radius)
            {
                continue;
            }
            cam.clear();
            cam.extend(mesh.positions.iter().map(|p| camera_from_world * p));
            self.stamp_gen = self.stamp_gen.wrapping_add(1);
            if self.stamp_gen == 0 {
                self.stamp.iter_mut().for_each(|s| *s = 0);
                self.stamp_gen = 1;
            }
            let id = mi as u32 + 1;
            for (ti, t) in mesh.triangles.iter().enumerate() {
                let tri = [cam[t[0] as usize], cam[t[1] as usize], cam[t[2] as usize]];
                let s = if shade {
                    let n = mesh.normals[ti];
                    let to_eye = eye - mesh.positions[t[0] as usize].coords;
                    let n = if n.dot(&to_eye) < 0.0 { -n } else { n };
                    let head = (n.dot(&to_eye) / to_eye.norm().max(1e-6)).max(0.0);
                    0.25 + 0.5 * n.dot(&light).max(0.0) + 0.3 * head
                } else {
                    0.0
                };
                // Alpha cut-outs only on meshes that have them: plain meshes take the
                // unchanged path (same pixels, same bytes).
                let cut = mesh.cutout(ti);
                self.clip_and_draw(&view, tri, id, mi, s, shade, cut.as_ref());
            }
        }
        self.cam = cam;
    }

    #[allow(clippy::too_many_arguments)]
    fn clip_and_draw(
        &mut self,
        view: &View,
        tri: [Point3<f32>; 3],
        id: u32,
        mi: usize,
        s: f32,
        shade: bool,
        cut: Option<&Cutout<'_>>,
    ) {
        let inside = tri.map(|p| p.z >= NEAR_M);
        let n_in = inside.iter().filter(|&&b| b).count();
        if n_in == 0 {
            return;
        }
        if n_in == 3 {
            self.draw(view, &tri, id, mi, s, shade, cut);
            return;
        }
        self.truncated[mi] = true;
        // Sutherland–Hodgman against z = NEAR_M: at most 4 vertices (texture coordinates
        // interpolated along for cut-outs).
        let mut poly = [Point3::origin(); 4];
        let uv = cut.map_or([[0.0; 2]; 3], |k| k.uv);
        let mut poly_uv = [[0f32; 2]; 4];
        let mut n = 0;
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            let (ia, ib) = (inside[i], inside[(i + 1) % 3]);
            if ia {
                poly[n] = a;
                poly_uv[n] = uv[i];
                n += 1;
            }
            if ia != ib {
                let t = (NEAR_M - a.z) / (b.z - a.z);
                poly[n] = a + (b - a) * t;
                let (ua, ub) = (uv[i], uv[(i + 1) % 3]);
                poly_uv[n] = [ua[0] + (ub[0] - ua[0]) * t, ua[1] + (ub[1] - ua[1]) * t];
                n += 1;
            }
        }
        for i in 1..n.saturating_sub(1) {
            let k = cut.map(|k| Cutout {
                uv: [poly_uv[0], poly_uv[i], poly_uv[i + 1]],
                ..*k
            });
            self.draw(
                view,
                &[poly[0], poly[i], poly[i + 1]],
                id,
                mi,
                s,
                shade,
                k.as_ref(),
            );
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        view: &View,
        tri: &[Point3<f32>; 3],
        id: u32,
        mi: usize,
        s: f32,
        shade: bool,
        cut: Option<&Cutout<'_>>,
    ) {
        let mut cut = cut.copied();
        let mut sx = [0f32; 3];
        let mut sy = [0f32; 3];
        let mut iz = [0f32; 3];
        for i in 0..3 {
            iz[i] = 1.0 / tri[i].z;
            sx[i] = view.fx * tri[i].x * iz[i] + view.cx;
            sy[i] = view.fy * tri[i].y * iz[i] + view.cy;
        }
        let mut area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        if area < 0.0 {
            sx.swap(1, 2);
            sy.swap(1, 2);
            iz.swap(1, 2);
            if let Some(k) = cut.as_mut() {
                k.uv.swap(1, 2);
            }
            area = -area;
        }
        let (min_x, max_x) = (sx[0].min(sx[1]).min(sx[2]), sx[0].max(sx[1]).max(sx[2]));
        let (min_y, max_y) = (sy[0].min(sy[1]).min(sy[2]), sy[0].max(sy[1]).max(sy[2]));
        if min_x < 0.0 || min_y < 0.0 || max_x > view.w || max_y > view.h {
            self.truncated[mi] = true;
        }
        let x0 = (min_x - 0.5).ceil().max(0.0) as i64;
        let x1 = ((max_x - 0.5).floor() as i64).min(self.width as i64 - 1);
        let y0 = (min_y - 0.5).ceil().max(0.0) as i64;
        let y1 = ((max_y - 0.5).floor() as i64).min(self.height as i64 - 1);
        if x0 > x1 || y0 > y1 {
            return;
        }
        // Edge i is opposite vertex i: e_i(p) = cross(v_{i+2} − v_{i+1}, p − v_{i+1}).
        let edge = |i: usize, x: f32, y: f32| {
            let (a, b) = ((i + 1) % 3, (i + 2) % 3);
            (sx[b] - sx[a]) * (y - sy[a]) - (sy[b] - sy[a]) * (x - sx[a])
        };
        let dx = [0, 1, 2].map(|i| -(sy[(i + 2) % 3] - sy[(i + 1) % 3]));
        let width = self.width as usize;
        let stamp_id = self.stamp_gen;
        let mut covered = 0u32;
        let inv_area = 1.0 / area;
        let valid = std::mem::take(&mut self.valid);
        let mut truncated = false;
        for py in y0..=y1 {
            let yc = py as f32 + 0.5;
            let xc0 = x0 as f32 + 0.5;
            let e0 = [edge(0, xc0, yc), edge(1, xc0, yc), edge(2, xc0, yc)];
            // The row's span where every edge function is ≥ 0, widened by one pixel on each
            // side against rounding; the exact test below decides each pixel.
            let (mut lo, mut hi) = (x0, x1);
            let mut empty = false;
            for i in 0..3 {
                if dx[i] > 0.0 {
                    let bound = x0 as f32 - e0[i] / dx[i];
                    lo = lo.max(bound.ceil() as i64 - 1);
                } else if dx[i] < 0.0 {
                    let bound = x0 as f32 - e0[i] / dx[i];
                    hi = hi.min(bound.floor() as i64 + 1);
                } else if e0[i] < 0.0 {
                    empty = true;
                }
            }
            if empty || lo > hi {
                continue;
            }
            let row = py as usize * width;
            let span = row + lo as usize..row + hi as usize + 1;
            let k0 = (lo - x0) as f32;
            let pixels = self.inv_depth[span.clone()]
                .iter_mut()
                .zip(&mut self.ids[span.clone()])
                .zip(&mut self.stamp[span.clone()])
                .zip(&mut self.shade[span.clone()])
                .zip(&valid[span]);
            for (j, ((((inv, pid), st), sh), ok)) in pixels.enumerate() {
                let k = k0 + j as f32;
                let e = [e0[0] + k * dx[0], e0[1] + k * dx[1], e0[2] + k * dx[2]];
                if e[0] < 0.0 || e[1] < 0.0 || e[2] < 0.0 {
                    continue;
                }
                // A cut-out texel is not part of the silhouette (nor of the truncation).
                if let Some(k) = &cut {
                    if !k.keeps([e[0] * iz[0], e[1] * iz[1], e[2] * iz[2]]) {
                        continue;
                    }
                }
                if !ok {
                    truncated = true;
                    continue;
                }
                if *st != stamp_id {
                    *st = stamp_id;
                    covered += 1;
                }
                let w = (e[0] * iz[0] + e[1] * iz[1] + e[2] * iz[2]) * inv_area;
                if w > *inv {
                    *inv = w;
                    *pid = id;
                    if shade {
                        *sh = s;
                    }
                }
            }
        }
        self.valid = valid;
        if truncated {
            self.truncated[mi] = true;
        }
        self.coverage[mi] += covered;
    }

    /// The RGB image of `scene` seen from `world_from_camera` into `out` (tightly packed
    /// RGB8, resized as needed), with the default [`ShadingConfig`]: see [`crate::render`].
    /// Independent of the id pass (it draws its own supersampled visibility buffer). Sensor
    /// noise is seeded from a hash of the scene's geometry and numbered by the calls on this
    /// renderer; [`Renderer::rgb_with`] takes the seed, frame index and previous pose
    /// explicitly.
    pub fn rgb(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        out: &mut Vec<u8>,
    ) {
        let frame = FrameInfo {
            seed: crate::render::scene_hash(scene),
            frame: self.rgb_state.calls,
            previous: None,
        };
        self.rgb_with(
            scene,
            k,
            world_from_camera,
            &ShadingConfig::default(),
            &frame,
            out,
        );
    }

    /// The RGB image of `scene` under `config` for frame `frame` (see [`crate::render`]).
    pub fn rgb_with(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        config: &ShadingConfig,
        frame: &FrameInfo,
        out: &mut Vec<u8>,
    ) {
        self.rgb_state
            .render(scene, k, world_from_camera, config, frame, out);
        self.rgb_state.calls += 1;
    }

    /// Milliseconds of the last RGB frame per stage: visibility, shading, camera model.
    pub fn rgb_timing_ms(&self) -> [f64; 3] {
        self.rgb_state.timing_ms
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use nalgebra::Translation3;

    fn quad_scene(z: f32, half: f32, object: u32) -> SceneMesh {
        let mut m = Mesh::default();
        m.add_box(
            [-half as f64, -half as f64, z as f64],
            [half as f64, half as f64, z as f64 + 0.01],
        );
        SceneMesh::new(
            m.positions.iter().map(|p| p.cast::<f32>()).collect(),
            m.triangles,
            Some(object),
            Appearance {
                colour: [0.5; 3],
                pattern: Pattern::Plain,
                pattern_scale_m: 1.0,
            },
            Isometry3::identity(),
        )
    }

    #[test]
    fn a_square_covers_the_hand_computed_pixels() {
        // A 1 m square at 2 m with f = 100: 50 px wide, centred at (50, 50) of a 100x100 image.
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0, 100, 100).unwrap();
        let scene = Scene {
            meshes: vec![quad_scene(2.0, 0.5, 0)],
        };
        let mut r = Renderer::default();
        r.render(&scene, &k, &Isometry3::identity(), false);
        let n = r.ids.iter().filter(|&&i| i == 1).count();
        assert_eq!(n, 50 * 50);
        assert_eq!(r.coverage[0], 2500);
        assert!(!r.truncated[0]);
        let p = 50 * 100 + 50;
        assert!((r.depth(p) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn occlusion_coverage_and_truncation() {
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0, 100, 100).unwrap();
        // Front small square (±0.12 m at 1 m: x in [38, 62], 24 pixel centres), back large one.
        let scene = Scene {
            meshes: vec![quad_scene(1.0, 0.12, 0), quad_scene(2.0, 0.5, 1)],
        };
        let mut r = Renderer::default();
        r.render(&scene, &k, &Isometry3::identity(), true);
        let front = r.ids.iter().filter(|&&i| i == 1).count() as u32;
        let back = r.ids.iter().filter(|&&i| i == 2).count() as u32;
        assert_eq!(front, 24 * 24);
        assert_eq!(r.coverage[1], 2500);
        assert_eq!(back, 2500 - 576);
        // Move the camera so that the back square leaves the image on the left.
        let pose = Isometry3::from_parts(
            Translation3::new(-0.8, 0.0, 0.0),
            nalgebra::UnitQuaternion::identity(),
        );
        r.render(&scene, &k, &pose, false);
        assert!(r.truncated[1]);
        let mut rgb = Vec::new();
        r.render(&scene, &k, &Isometry3::identity(), true);
        r.rgb(&scene, &k, &Isometry3::identity(), &mut rgb);
        assert_eq!(rgb.len(), 3 * 100 * 100);
        assert!(rgb[3 * (50 * 100 + 50)] > 0);
    }

    #[test]
    fn triangles_crossing_the_near_plane_are_clipped() {
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0, 100, 100).unwrap();
        // A floor-like quad from behind the camera to far in front.
        let mut m = Mesh::default();
        m.add_box([-5.0, 1.0, -5.0], [5.0, 1.01, 20.0]);
        let scene = Scene {
            meshes: vec![SceneMesh::new(
                m.positions.iter().map(|p| p.cast::<f32>()).collect(),
                m.triangles,
                None,
                Appearance {
                    colour: [0.5; 3],
                    pattern: Pattern::Noise,
                    pattern_scale_m: 0.3,
                },
                Isometry3::identity(),
            )],
        };
        let mut r = Renderer::default();
        r.render(&scene, &k, &Isometry3::identity(), false);
        // Lower half of the image sees the floor (y down = +y); upper half sees nothing.
        assert!(r.ids[99 * 100 + 50] == 1 && r.ids[10 * 100 + 50] == 0);
        assert!(r.truncated[0]);
        assert!((0..100 * 100).all(|p| r.depth(p).is_infinite() || r.depth(p) >= NEAR_M));
    }

    #[test]
    fn render_within_draws_only_what_the_original_camera_saw() {
        // A 45° upright view of a 100x100 original: its 142x142 canvas corners are outside.
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0, 100, 100).unwrap();
        let theta = std::f64::consts::FRAC_PI_4;
        let up = ardet_orient::upright_view(
            &k,
            &Isometry3::identity(),
            theta,
            ardet_orient::Canvas::Expand,
        )
        .unwrap();
        let scene = Scene {
            meshes: vec![quad_scene(1.0, 5.0, 0)],
        }; // fills every view
        let mut r = Renderer::default();
        r.render_within(
            &scene,
            &up.intrinsics,
            &up.world_from_camera,
            &up.original_from_upright,
            (100, 100),
        );
        let drawn = r.ids.iter().filter(|&&i| i == 1).count() as f64;
        // Area preserved by the rotation: about 100 x 100 pixels drawn, the corners empty.
        assert!((drawn - 10_000.0).abs() < 300.0, "{drawn}");
        assert_eq!(r.ids[0], 0);
        let (w, h) = (up.intrinsics.width as usize, up.intrinsics.height as usize);
        assert_eq!(r.ids[(h / 2) * w + w / 2], 1);
        assert!(r.truncated[0]);
    }
}
