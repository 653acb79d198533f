//! Lights of the RGB pass and their shadow maps, built once per scene.
//!
//! * Point lights (the ceiling lamp) cast shadows through a cube shadow map (six 90° faces,
//!   planar depth per face), looked up with a normal offset and 2x2 percentage-closer
//!   filtering.
//! * Directional lights (the sun through the window) cast shadows through an orthographic
//!   shadow map over the scene; a window light is also restricted to the rays that pass
//!   through its window rectangle (soft-edged), and the window wall itself does not cast.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::vis::{Pinhole, VisBuffer};
use super::{LightRig, LightSpec, ShadingConfig};
use crate::raster::Scene;
use crate::rng::mix64;

/// A cube shadow map around a point.
#[derive(Debug, Clone)]
pub(crate) struct CubeShadow {
    n: usize,
    /// Per face (+x, −x, +y, −y, +z, −z): `face_from_world` rotation rows `[right, down,
    /// forward]` and planar depth per texel (infinite where nothing was drawn).
    faces: Vec<(Matrix3<f32>, Vec<f32>)>,
}

/// An orthographic shadow map along a direction.
#[derive(Debug, Clone)]
pub(crate) struct OrthoShadow {
    right: Vector3<f32>,
    up: Vector3<f32>,
    forward: Vector3<f32>,
    x0: f32,
    y0: f32,
    texel: f32,
    n: usize,
    /// Depth along `forward` per texel (infinite where nothing was drawn).
    depth: Vec<f32>,
}

/// A window in a wall.
#[derive(Debug, Clone)]
pub(crate) struct Window {
    /// The wall mesh it is in.
    pub mesh: usize,
    pub centre: Point3<f32>,
    /// Into the room.
    pub normal: Vector3<f32>,
    /// Horizontal and vertical in-plane axes.
    pub axes: [Vector3<f32>; 2],
    pub half: [f32; 2],
    /// Radiance of the view out of the window (top, bottom), linear.
    pub sky: [[f32; 3]; 2],
}

impl Window {
    /// In-plane coordinates of `p` (on or off the wall plane).
    #[inline]
    pub fn local(&self, p: &Point3<f32>) -> [f32; 2] {
        let d = p - self.centre;
        [d.dot(&self.axes[0]), d.dot(&self.axes[1])]
    }
}

/// A point light.
#[derive(Debug, Clone)]
pub(crate) struct PointLight {
    pub pos: Point3<f32>,
    pub intensity: [f32; 3],
    pub shadow: Option<CubeShadow>,
}

/// A directional light (`dir`: the direction light travels).
#[derive(Debug, Clone)]
pub(crate) struct DirLight {
    pub dir: Vector3<f32>,
    pub irradiance: [f32; 3],
    pub window: Option<Window>,
    pub shadow: Option<OrthoShadow>,
}

/// Everything that lights a scene.
#[derive(Debug, Clone, Default)]
pub(crate) struct LightSetup {
    /// Ambient irradiance seen by an upward (`+y`) and a downward normal.
    pub ambient_up: [f32; 3],
    pub ambient_down: [f32; 3],
    pub points: Vec<PointLight>,
    pub dirs: Vec<DirLight>,
}

/// Warm white of a 3000 K lamp, linear, relative to green... normalised to luminance ≈ 1.
const LAMP: [f32; 3] = [1.08, 0.98, 0.80];
/// Daylight through glass.
const SUN: [f32; 3] = [1.0, 1.0, 0.98];

fn scale(c: [f32; 3], s: f32) -> [f32; 3] {
    c.map(|v| v * s)
}

/// Axis-aligned bounds of the room shell (meshes without an object), if it looks like a room.
fn room_box(scene: &Scene) -> Option<(Point3<f32>, Point3<f32>)> {
    let mut lo = Point3::new(f32::MAX, f32::MAX, f32::MAX);
    let mut hi = Point3::new(f32::MIN, f32::MIN, f32::MIN);
    for m in scene.meshes.iter().filter(|m| m.object.is_none()) {
        for p in &m.positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let ok = (0..3).all(|i| hi[i] - lo[i] > 1.0);
    ok.then_some((lo, hi))
}

impl LightSetup {
    /// The lights of `scene` under `config`, shadow maps included.
    pub fn build(scene: &Scene, config: &ShadingConfig) -> LightSetup {
        // The ambient term has the lamp's colour in a room, white with explicit lights.
        let tint = match config.lights {
            LightRig::Room => LAMP,
            LightRig::Custom(_) => [1.0; 3],
        };
        let mut setup = LightSetup {
            ambient_up: scale(tint, config.ambient_up),
            ambient_down: scale(tint, config.ambient_down),
            ..LightSetup::default()
        };
        match &config.lights {
            LightRig::Custom(specs) => {
                for s in specs {
                    match *s {
                        LightSpec::Point {
                            position,
                            intensity,
                        } => setup.points.push(PointLight {
                            pos: Point3::from(position),
                            intensity,
                            shadow: None,
                        }),
                        LightSpec::Directional {
                            direction,
                            irradiance,
                        } => {
                            if let Some(dir) = Vector3::from(direction).try_normalize(1e-9) {
                                setup.dirs.push(DirLight {
                                    dir,
                                    irradiance,
                                    window: None,
                                    shadow: None,
                                });
                            }
                        }
                    }
                }
            }
            LightRig::Room => {
                if let Some((lo, hi)) = room_box(scene) {
                    setup.room_lights(scene, config, lo, hi);
                }
            }
        }
        if config.shadows {
            let n = config.shadow_map_size.clamp(16, 4096) as usize;
            let mut vb = VisBuffer::default();
            let mut scratch = Vec::new();
            for l in &mut setup.points {
                l.shadow = Some(CubeShadow::build(scene, &l.pos, n, &mut vb, &mut scratch));
            }
            for l in &mut setup.dirs {
                let skip = l.window.as_ref().map(|w| w.mesh);
                l.shadow = Some(OrthoShadow::build(scene, &l.dir, 2 * n, skip, &mut vb));
            }
        }
        setup
    }

    /// The ceiling lamp and a window in one wall, placed from the room's own geometry.
    fn room_lights(
        &mut self,
        scene: &Scene,
        config: &ShadingConfig,
        lo: Point3<f32>,
        hi: Point3<f32>,
    ) {
        let c = nalgebra::center(&lo, &hi);
        if config.ceiling_intensity > 0.0 {
            self.points.push(PointLight {
                pos: Point3::new(c.x, hi.y - 0.05, c.z),
                intensity: scale(LAMP, config.ceiling_intensity),
                shadow: None,
            });
        }
        if config.window_irradiance <= 0.0 {
            return;
        }
        // A room-specific choice of wall, sun azimuth and window offset: a hash of its size.
        let h = mix64(
            (hi.x - lo.x).to_bits() as u64
                ^ ((hi.z - lo.z).to_bits() as u64) << 32
                ^ (hi.y - lo.y).to_bits() as u64,
        );
        let side = (h % 4) as usize;
        let (normal, along, plane_pt) = match side {
            0 => (Vector3::x(), Vector3::z(), Point3::new(lo.x, 0.0, c.z)),
            1 => (-Vector3::x(), Vector3::z(), Point3::new(hi.x, 0.0, c.z)),
            2 => (Vector3::z(), Vector3::x(), Point3::new(c.x, 0.0, lo.z)),
            _ => (-Vector3::z(), Vector3::x(), Point3::new(c.x, 0.0, hi.z)),
        };
        // The wall mesh: a shell mesh whose vertices all lie on that plane.
        let on_plane = |p: &Point3<f32>| (p - plane_pt).dot(&normal).abs() < 1e-3;
        let Some(mesh) = scene
            .meshes
            .iter()
            .position(|m| m.object.is_none() && m.positions.iter().all(on_plane))
        else {
            return;
        };
        let wall_len = (hi - lo).dot(&along).abs();
        let height = hi.y - lo.y;
        let half_w = (0.5 * wall_len - 0.4).clamp(0.2, 0.8);
        let sill = (0.9f32).min(0.3 * height);
        let top = (sill + 1.3).min(height - 0.25);
        let half_h = 0.5 * (top - sill).max(0.2);
        let room_half = 0.5 * wall_len;
        let slack = (room_half - half_w - 0.2).max(0.0);
        let offset = slack * (((h >> 8) % 1000) as f32 / 500.0 - 1.0);
        let centre = Point3::new(plane_pt.x, lo.y + sill + half_h, plane_pt.z) + along * offset;
        let el = (30.0f32 + 20.0 * ((h >> 20) % 100) as f32 / 100.0).to_radians();
        let az = (if (h >> 40) & 1 == 0 { 1.0 } else { -1.0 }) * 25f32.to_radians();
        let dir = normal * (el.cos() * az.cos()) + along * (el.cos() * az.sin())
            - Vector3::y() * el.sin();
        self.dirs.push(DirLight {
            dir,
            irradiance: scale(SUN, config.window_irradiance),
            window: Some(Window {
                mesh,
                centre,
                normal,
                axes: [along, Vector3::y()],
                half: [half_w, half_h],
                sky: [
                    scale([0.80, 0.90, 1.05], config.window_radiance),
                    scale([0.75, 0.78, 0.72], config.window_radiance * 0.7),
                ],
            }),
            shadow: None,
        });
    }
}

impl CubeShadow {
    fn build(
        scene: &Scene,
        pos: &Point3<f32>,
        n: usize,
        vb: &mut VisBuffer,
        scratch: &mut Vec<Point3<f32>>,
    ) -> CubeShadow {
        let dirs: [Vector3<f32>; 6] = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
        ];
        let half = n as f32 * 0.5;
        let cam = Pinhole {
            fx: half,
            fy: half,
            cx: half,
            cy: half,
        };
        let faces = dirs
            .iter()
            .map(|f| {
                let down = if f.y.abs() > 0.5 {
                    Vector3::z()
                } else {
                    -Vector3::y()
                };
                let right = down.cross(f);
                let rows =
                    Matrix3::from_rows(&[right.transpose(), down.transpose(), f.transpose()]);
                let rot =
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rows));
                let face_from_world =
                    Isometry3::from_parts(Translation3::from(-(rot * pos.coords)), rot);
                vb.reset(n, n);
                vb.draw_scene(scene, &face_from_world, &cam, None, scratch);
                let depth = vb
                    .close
                    .iter()
                    .map(|&c| if c > 0.0 { 1.0 / c } else { f32::INFINITY })
                    .collect();
                (rows, depth)
            })
            .collect();
        CubeShadow { n, faces }
    }

    /// Fraction of light reaching `p` (normal `nrm`) from the centre `pos`, in `[0, 1]`.
    pub fn visibility(&self, pos: &Point3<f32>, p: &Point3<f32>, nrm: &Vector3<f32>) -> f32 {
        let v0 = p - pos;
        let dist = v0.norm();
        // Normal offset of ~1.5 texels at this distance (a face texel spans 2·z / n).
        let texel = 2.0 * dist / self.n as f32;
        let v = v0 + nrm * (1.5 * texel);
        let a = v.map(f32::abs);
        let face = if a.x >= a.y && a.x >= a.z {
            if v.x > 0.0 { 0 } else { 1 }
        } else if a.y >= a.z {
            if v.y > 0.0 { 2 } else { 3 }
        } else if v.z > 0.0 {
            4
        } else {
            5
        };
        let (rows, depth) = &self.faces[face];
        let c = rows * v;
        if c.z <= 1e-6 {
            return 1.0;
        }
        let half = self.n as f32 * 0.5;
        let x = half * c.x / c.z + half - 0.5;
        let y = half * c.y / c.z + half - 0.5;
        pcf(depth, self.n, x, y, c.z - (0.01 + texel))
    }
}

/// 2x2 percentage-closer filtering: the bilinear weight of the texels around `(x, y)`
/// (texel-centre coordinates) whose depth is at least `z` (clamped at the map's borders).
#[inline]
fn pcf(depth: &[f32], n: usize, x: f32, y: f32, z: f32) -> f32 {
    let (xf, yf) = (super::texture::floor(x), super::texture::floor(y));
    let (fx, fy) = (x - xf, y - yf);
    let m = n as i64 - 1;
    let (xi, yi) = (xf as i64, yf as i64);
    let lit = |xx: i64, yy: i64| {
        let (xx, yy) = (xx.clamp(0, m) as usize, yy.clamp(0, m) as usize);
        if depth[yy * n + xx] >= z { 1.0 } else { 0.0 }
    };
    let top = lit(xi, yi) * (1.0 - fx) + lit(xi + 1, yi) * fx;
    let bottom = lit(xi, yi + 1) * (1.0 - fx) + lit(xi + 1, yi + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

impl OrthoShadow {
    fn build(
        scene: &Scene,
        dir: &Vector3<f32>,
        n: usize,
        skip: Option<usize>,
        vb: &mut VisBuffer,
    ) -> OrthoShadow {
        let forward = *dir;
        let hint = if forward.y.abs() < 0.9 {
            Vector3::y()
        } else {
            Vector3::x()
        };
        let right = hint
            .cross(&forward)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::x);
        let up = forward.cross(&right);
        let (mut x0, mut x1, mut y0, mut y1, mut d1) =
            (f32::MAX, f32::MIN, f32::MAX, f32::MIN, f32::MIN);
        for m in &scene.meshes {
            for p in &m.positions {
                let (x, y, d) = (
                    p.coords.dot(&right),
                    p.coords.dot(&up),
                    p.coords.dot(&forward),
                );
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
                d1 = d1.max(d);
            }
        }
        let texel = ((x1 - x0).max(y1 - y0) / n as f32).max(1e-6);
        let far = d1 + 1.0;
        vb.reset(n, n);
        for (mi, m) in scene.meshes.iter().enumerate() {
            if Some(mi) == skip {
                continue;
            }
            for (ti, t) in m.triangles.iter().enumerate() {
                let v = t.map(|i| m.positions[i as usize].coords);
                let sx = v.map(|p| (p.dot(&right) - x0) / texel);
                let sy = v.map(|p| (p.dot(&up) - y0) / texel);
                let c = v.map(|p| far - p.dot(&forward));
                let cut = m.cutout(ti);
                vb.draw(sx, sy, c, [1.0; 3], mi as u32 + 1, ti as u32, cut.as_ref());
            }
        }
        let depth = vb
            .close
            .iter()
            .map(|&c| if c > 0.0 { far - c } else { f32::INFINITY })
            .collect();
        OrthoShadow {
            right,
            up,
            forward,
            x0,
            y0,
            texel,
            n,
            depth,
        }
    }

    /// Fraction of the light reaching `p` (normal `nrm`), in `[0, 1]`.
    pub fn visibility(&self, p: &Point3<f32>, nrm: &Vector3<f32>) -> f32 {
        let q = p.coords + nrm * (1.5 * self.texel);
        let x = (q.dot(&self.right) - self.x0) / self.texel - 0.5;
        let y = (q.dot(&self.up) - self.y0) / self.texel - 0.5;
        let d = q.dot(&self.forward);
        pcf(&self.depth, self.n, x, y, d - (0.01 + self.texel))
    }
}
