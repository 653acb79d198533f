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
//! or on the projected triangle (spec §3's pixel convention). Depth is the camera-frame z,
//! interpolated perspective-correctly (1/z is affine in screen space). Triangles are clipped
//! against the near plane [`NEAR_M`] and drawn double-sided (user meshes have any winding).

use nalgebra::{Isometry3, Point3, Vector3};

use ardet_core::Intrinsics;

use crate::render::vis::Cutout;
use crate::render::{FrameInfo, RgbState, ShadingConfig};
pub use crate::scene::{NEAR_M, Scene, SceneMesh, SurfaceMaterials};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::room::{Appearance, Pattern};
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
            &up.world_from_virtual,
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
