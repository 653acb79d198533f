//! The visibility rasteriser of the RGB pass and of the shadow maps: per sample the winning
//! mesh, triangle and closeness (`1/z` for perspective views, an affine closeness for
//! orthographic ones). Same pixel-centre and edge conventions as [`crate::raster`]'s id pass;
//! alpha cut-outs through [`super::texture::cutout_keeps`].

use nalgebra::{Isometry3, Point3};

use super::texture::cutout_keeps;
use crate::material::Texture;
use crate::scene::{NEAR_M, Scene, SceneMesh};

/// A per-triangle alpha cut-out: the vertices' texture coordinates, texture and threshold.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cutout<'a> {
    pub uv: [[f32; 2]; 3],
    pub tex: &'a Texture,
    pub cutoff: f32,
}

impl Cutout<'_> {
    /// Whether the point with (unnormalised, perspective-corrected) barycentric weights `b`
    /// is kept.
    #[inline]
    pub fn keeps(&self, b: [f32; 3]) -> bool {
        let s = b[0] + b[1] + b[2];
        if s == 0.0 {
            return true;
        }
        let inv = 1.0 / s;
        let u = (b[0] * self.uv[0][0] + b[1] * self.uv[1][0] + b[2] * self.uv[2][0]) * inv;
        let v = (b[0] * self.uv[0][1] + b[1] * self.uv[1][1] + b[2] * self.uv[2][1]) * inv;
        cutout_keeps(self.tex, self.cutoff, [u, v])
    }
}

/// Visibility samples of one view.
#[derive(Debug, Clone, Default)]
pub(crate) struct VisBuffer {
    pub w: usize,
    pub h: usize,
    /// Closeness per sample (bigger wins; 0 = nothing).
    pub close: Vec<f32>,
    /// Mesh index + 1 per sample (0 = nothing).
    pub mesh: Vec<u32>,
    /// Triangle index per sample.
    pub tri: Vec<u32>,
}

/// A pinhole camera in pixel units of the buffer it draws into.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pinhole {
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
}

impl VisBuffer {
    pub fn reset(&mut self, w: usize, h: usize) {
        self.w = w;
        self.h = h;
        for v in [&mut self.mesh, &mut self.tri] {
            v.clear();
            v.resize(w * h, 0);
        }
        self.close.clear();
        self.close.resize(w * h, 0.0);
    }

    /// Draws a triangle given in buffer pixel coordinates `(sx, sy)` with closeness `c`
    /// (affine in screen space) and perspective weights `q` (`1/z` per vertex for a
    /// perspective view, ones for an orthographic one).
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        mut sx: [f32; 3],
        mut sy: [f32; 3],
        mut c: [f32; 3],
        mut q: [f32; 3],
        mesh: u32,
        tri: u32,
        cut: Option<&Cutout<'_>>,
    ) {
        let mut area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        let mut cut = cut.copied();
        if area < 0.0 {
            sx.swap(1, 2);
            sy.swap(1, 2);
            c.swap(1, 2);
            q.swap(1, 2);
            if let Some(k) = cut.as_mut() {
                k.uv.swap(1, 2);
            }
            area = -area;
        }
        let (min_x, max_x) = (sx[0].min(sx[1]).min(sx[2]), sx[0].max(sx[1]).max(sx[2]));
        let (min_y, max_y) = (sy[0].min(sy[1]).min(sy[2]), sy[0].max(sy[1]).max(sy[2]));
        let x0 = (min_x - 0.5).ceil().max(0.0) as i64;
        let x1 = ((max_x - 0.5).floor() as i64).min(self.w as i64 - 1);
        let y0 = (min_y - 0.5).ceil().max(0.0) as i64;
        let y1 = ((max_y - 0.5).floor() as i64).min(self.h as i64 - 1);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let edge = |i: usize, x: f32, y: f32| {
            let (a, b) = ((i + 1) % 3, (i + 2) % 3);
            (sx[b] - sx[a]) * (y - sy[a]) - (sy[b] - sy[a]) * (x - sx[a])
        };
        let dx = [0, 1, 2].map(|i| -(sy[(i + 2) % 3] - sy[(i + 1) % 3]));
        let inv_area = 1.0 / area;
        for py in y0..=y1 {
            let yc = py as f32 + 0.5;
            let xc0 = x0 as f32 + 0.5;
            let e0 = [edge(0, xc0, yc), edge(1, xc0, yc), edge(2, xc0, yc)];
            let (mut lo, mut hi) = (x0, x1);
            let mut empty = false;
            for i in 0..3 {
                if dx[i] > 0.0 {
                    lo = lo.max((x0 as f32 - e0[i] / dx[i]).ceil() as i64 - 1);
                } else if dx[i] < 0.0 {
                    hi = hi.min((x0 as f32 - e0[i] / dx[i]).floor() as i64 + 1);
                } else if e0[i] < 0.0 {
                    empty = true;
                }
            }
            if empty || lo > hi {
                continue;
            }
            let row = py as usize * self.w;
            for px in lo..=hi {
                let k = (px - x0) as f32;
                let e = [e0[0] + k * dx[0], e0[1] + k * dx[1], e0[2] + k * dx[2]];
                if e[0] < 0.0 || e[1] < 0.0 || e[2] < 0.0 {
                    continue;
                }
                let p = row + px as usize;
                let w = (e[0] * c[0] + e[1] * c[1] + e[2] * c[2]) * inv_area;
                if w <= self.close[p] {
                    continue;
                }
                if let Some(k) = &cut {
                    if !k.keeps([e[0] * q[0], e[1] * q[1], e[2] * q[2]]) {
                        continue;
                    }
                }
                self.close[p] = w;
                self.mesh[p] = mesh;
                self.tri[p] = tri;
            }
        }
    }

    /// Draws `scene` (all meshes but `skip`) through a pinhole camera at `camera_from_world`,
    /// near-clipped at [`NEAR_M`], closeness `1/z`.
    pub fn draw_scene(
        &mut self,
        scene: &Scene,
        camera_from_world: &Isometry3<f32>,
        cam: &Pinhole,
        skip: Option<usize>,
        scratch: &mut Vec<Point3<f32>>,
    ) {
        let (w, h) = (self.w as f32, self.h as f32);
        let planes = [
            nalgebra::Vector3::new(cam.fx, 0.0, cam.cx),
            nalgebra::Vector3::new(-cam.fx, 0.0, w - cam.cx),
            nalgebra::Vector3::new(0.0, cam.fy, cam.cy),
            nalgebra::Vector3::new(0.0, -cam.fy, h - cam.cy),
        ]
        .map(|n| n / n.norm());
        for (mi, mesh) in scene.meshes.iter().enumerate() {
            if Some(mi) == skip {
                continue;
            }
            let c = camera_from_world * mesh.centre;
            if c.z + mesh.radius < NEAR_M || planes.iter().any(|n| n.dot(&c.coords) < -mesh.radius)
            {
                continue;
            }
            scratch.clear();
            scratch.extend(mesh.positions.iter().map(|p| camera_from_world * p));
            for (ti, t) in mesh.triangles.iter().enumerate() {
                let tri = t.map(|i| scratch[i as usize]);
                let cut = mesh.cutout(ti);
                self.clip_and_draw(cam, tri, mi as u32 + 1, ti as u32, cut.as_ref());
            }
        }
    }

    fn clip_and_draw(
        &mut self,
        cam: &Pinhole,
        tri: [Point3<f32>; 3],
        mesh: u32,
        ti: u32,
        cut: Option<&Cutout<'_>>,
    ) {
        let inside = tri.map(|p| p.z >= NEAR_M);
        let n_in = inside.iter().filter(|&&b| b).count();
        if n_in == 0 {
            return;
        }
        let uv = cut.map_or([[0.0; 2]; 3], |k| k.uv);
        let mut poly = [(Point3::origin(), [0f32; 2]); 4];
        let mut n = 0;
        if n_in == 3 {
            for i in 0..3 {
                poly[i] = (tri[i], uv[i]);
            }
            n = 3;
        } else {
            for i in 0..3 {
                let j = (i + 1) % 3;
                if inside[i] {
                    poly[n] = (tri[i], uv[i]);
                    n += 1;
                }
                if inside[i] != inside[j] {
                    let t = (NEAR_M - tri[i].z) / (tri[j].z - tri[i].z);
                    poly[n] = (
                        tri[i] + (tri[j] - tri[i]) * t,
                        [
                            uv[i][0] + (uv[j][0] - uv[i][0]) * t,
                            uv[i][1] + (uv[j][1] - uv[i][1]) * t,
                        ],
                    );
                    n += 1;
                }
            }
        }
        for i in 1..n.saturating_sub(1) {
            let vs = [poly[0], poly[i], poly[i + 1]];
            let q = vs.map(|(p, _)| 1.0 / p.z);
            let sx = [0, 1, 2].map(|k| cam.fx * vs[k].0.x * q[k] + cam.cx);
            let sy = [0, 1, 2].map(|k| cam.fy * vs[k].0.y * q[k] + cam.cy);
            let k = cut.map(|k| Cutout {
                uv: vs.map(|(_, uv)| uv),
                ..*k
            });
            self.draw(sx, sy, q, q, mesh, ti, k.as_ref());
        }
    }
}

impl SceneMesh {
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
