//! The RGB pass: what a real CNN sees ([`crate::raster::Renderer::rgb`]).
//!
//! The id/depth pass ([`crate::raster`]) is untouched by everything here: ground truth,
//! depth maps and sessions without images keep their bytes. The RGB pass draws its own
//! visibility buffer and shades it:
//!
//! 1. **Visibility, anti-aliased.** The scene is rasterised at `supersample`² samples per
//!    pixel (2x2 by default; same pixel-centre convention, near clipping and alpha
//!    cut-outs as the id pass) into a buffer of (mesh, triangle, 1/z). Shading is
//!    multisample-style: within a pixel the samples are grouped by triangle, each group is
//!    shaded **once**, at the centroid of its samples (inside the triangle, as triangles are
//!    convex), and weighted by its share of the samples. Edges get `supersample`² coverage
//!    levels while a pixel costs about one shading evaluation away from edges.
//! 2. **Perspective-correct attributes.** A shading point is the intersection of the pixel
//!    ray with its triangle (Möller–Trumbore in world space), whose barycentrics are exactly
//!    the perspective-correct interpolation of `u/z, v/z, 1/z`. Two more rays, one pixel
//!    to the right and one down, hit the triangle's plane and give the screen-space UV
//!    derivatives analytically (ray differentials).
//! 3. **Textures** ([`texture`]): decoded sRGB → linear once per texture into a box-filtered
//!    mip pyramid (process-wide cache keyed by the `Arc<Texture>`), sampled trilinearly with
//!    wrap addressing at `lod = log2(footprint in texels)`; alpha cut-outs
//!    ([`texture::cutout_keeps`], nearest level-0 texel) drop texels in the id pass (only on
//!    meshes that have cut-out materials), the RGB visibility pass and the shadow maps
//!    alike. Plain meshes keep their [`crate::room::Appearance`]: colour × procedural
//!    pattern in the object frame.
//! 4. **Shading model**: Lambertian, in linear light. A white surface under unit irradiance
//!    has unit radiance (no 1/π). Radiance = albedo · (ambient(n) + Σ lights); ambient is
//!    hemispherical, blending [`ShadingConfig::ambient_down`] (what a downward normal sees:
//!    the lit floor) and [`ShadingConfig::ambient_up`] (an upward normal: the ceiling) by
//!    `n_y`. Smooth shading normals ([`ShadingConfig::smooth_normals_deg`]: corner normals
//!    averaged over faces within a 35° crease, welded by position), facing the camera; the
//!    shadow lookups offset along the face normal.
//! 5. **Lights** ([`LightRig::Room`], placed from the room shell's bounds): a warm ceiling
//!    lamp, a point 5 cm below the ceiling centre (irradiance `I cos θ / d²`); and the sun
//!    through a window in one wall (wall, window offset, sun azimuth ±25° and elevation
//!    30–50° hashed from the room size; 1.3 m high, sill at 0.9 m), a directional light that
//!    only reaches points whose ray to the sun passes through the window rectangle (soft
//!    edge widening with distance). The window itself is emissive (a sky/ground gradient).
//!    [`LightRig::Custom`] replaces them with explicit point / directional lights.
//! 6. **Shadows: shadow maps**, built once per scene ([`light`]), not per frame: a cube map
//!    (6 x `shadow_map_size`² planar depths) for each point light, an orthographic map
//!    (`2·shadow_map_size`² over the scene) for each directional light (the window wall does
//!    not cast). Lookups use a normal offset of 1.5 texels plus a 1 cm bias and 2x2 PCF.
//!    The maps are cached in the renderer, keyed by a hash of the scene's geometry and the
//!    shading config, so a session pays for them once.
//! 7. **Camera** ([`post`]): exposure ([`Exposure::Auto`]: the frame's geometric-mean
//!    luminance mapped to `key`, default 0.18, or a fixed scale); motion blur along
//!    per-pixel motion vectors reprojected to the previous pose
//!    ([`FrameInfo::previous`], blur length = displacement · exposure time / frame interval);
//!    defocus from a thin lens focused at the centre pixel's depth (circle of confusion
//!    `aperture · f_px · |1/z − 1/z_focus|`, blended from two binomial blurs, ≤ 2 px);
//!    sensor noise (shot + read, [`SensorNoise`], deterministic from `(seed, frame)`);
//!    an exponential highlight shoulder above 0.8; `linear_to_srgb`; optionally JPEG-like
//!    8x8 DCT quantisation ([`ShadingConfig::jpeg_quality`], off by default).
//!
//! **Not modelled**: specular / glossy reflection, global illumination beyond the constant
//! hemispherical ambient (no colour bleeding, no ambient occlusion), subsurface scattering,
//! smooth (vertex) normals and normal maps, transparency other than cut-outs, lens
//! distortion, vignetting, chromatic aberration, rolling shutter, white balance and the
//! phone's sharpening / denoising.
//!
//! **Determinism**: every stage is a pure function of its inputs; the parallel stages
//! (shading and camera passes, row-parallel through rayon) compute each row independently
//! and reduce row sums in order, so the bytes do not depend on the thread count.
//!
//! **Cost** (release, one core, 640x480, ms per frame; `examples/rgb_timing.rs`, first 40
//! frames of three rooms; built-in furniture / textured asset rooms): visibility at 2x2
//! 11 / 13 (2.9 / 4.4 at 1x1), shading 40 / 63 (of which shadow lookups ≈ 14 / 9 and
//! textures ≈ 25 in asset rooms), camera model 14 (noise + defocus ≈ 9; motion blur +15,
//! JPEG-like +10 when on); in all ≈ 65 / 90, against 3.3 / 4.6 for the id pass. Light
//! set-up and shadow maps ≈ 30 ms once per room; smooth normals and mip pyramids once per
//! scene / texture.

pub mod light;
mod normals;
pub mod post;
pub mod texture;
pub(crate) mod vis;

use std::sync::Arc;

use ardet_core::Intrinsics;
use nalgebra::{Isometry3, Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use self::light::LightSetup;
use self::vis::{Pinhole, VisBuffer};
use crate::rng::mix64;
use crate::scene::{Scene, pattern};

/// Exposure control.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exposure {
    /// Auto-exposure: the frame's geometric-mean luminance is mapped to `key` (0.18: the
    /// photographic middle grey), the scale clamped to `[1/64, 64]`.
    Auto {
        /// Target geometric-mean luminance, linear.
        key: f32,
    },
    /// A fixed scale of the scene's linear radiance (`2^EV`).
    Fixed {
        /// Linear multiplier.
        scale: f32,
    },
}

/// Sensor noise in electrons at the (exposed) white level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Electrons at white (1.0 after exposure). 3000: a phone pixel binned down to 640 px.
    pub full_well_e: f32,
    /// Read noise, electrons (3).
    pub read_noise_e: f32,
}

impl Default for SensorNoise {
    fn default() -> Self {
        SensorNoise {
            full_well_e: 3000.0,
            read_noise_e: 3.0,
        }
    }
}

/// One explicit light of [`LightRig::Custom`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightSpec {
    /// A point light: irradiance `intensity · cos θ / d²`.
    Point {
        /// World position.
        position: [f32; 3],
        /// Linear RGB intensity.
        intensity: [f32; 3],
    },
    /// A directional light: irradiance `irradiance · cos θ`.
    Directional {
        /// Direction the light travels, world.
        direction: [f32; 3],
        /// Linear RGB irradiance on a surface facing it.
        irradiance: [f32; 3],
    },
}

/// Where the lights come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LightRig {
    /// A ceiling lamp and a sunlit window, placed from the room shell (meshes without an
    /// object); only the ambient term when the scene has no shell.
    #[default]
    Room,
    /// These lights (and the ambient term).
    Custom(Vec<LightSpec>),
}

/// Shading and camera model of the RGB pass (defaults documented per field).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShadingConfig {
    /// Visibility samples per pixel side (2: 2x2 supersampling; 1 turns AA off; ≤ 4).
    pub supersample: u32,
    /// Ambient irradiance on an upward-facing surface (0.20).
    pub ambient_up: f32,
    /// Ambient irradiance on a downward-facing surface (0.28: the lit floor bounces more than
    /// the ceiling).
    pub ambient_down: f32,
    /// Lights.
    pub lights: LightRig,
    /// Ceiling lamp intensity for [`LightRig::Room`] (4.0: irradiance 0.64 on the floor 2.5 m
    /// below).
    pub ceiling_intensity: f32,
    /// Sun irradiance through the window for [`LightRig::Room`] (3.0; 0 turns the window
    /// off).
    pub window_irradiance: f32,
    /// Radiance of the view out of the window (2.0).
    pub window_radiance: f32,
    /// Crease angle of the smooth shading normals, degrees (35: cylinders and rounded
    /// shapes shade smoothly, box edges stay hard); 0 for flat (face) normals.
    pub smooth_normals_deg: f32,
    /// Shadow maps on (true).
    pub shadows: bool,
    /// Cube-face side of a point light's shadow map, texels (512; the directional map is
    /// twice that).
    pub shadow_map_size: u32,
    /// Exposure (auto, key 0.18).
    pub exposure: Exposure,
    /// Sensor noise (`Some(default)`), `None` for none.
    pub noise: Option<SensorNoise>,
    /// Lens aperture diameter for defocus, metres (2.5 mm: a 4.4 mm f/1.8 phone lens);
    /// 0 turns defocus off.
    pub aperture_m: f32,
    /// Exposure time for motion blur, seconds (1/60); blur needs [`FrameInfo::previous`].
    pub exposure_time_s: f32,
    /// Highlight shoulder of the tone curve (true): identity up to 0.8, then an exponential
    /// roll-off towards white; false clips at 1.
    pub highlight_shoulder: bool,
    /// JPEG-like compression quality (1–100); `None` (the default) for none.
    pub jpeg_quality: Option<u8>,
}

impl Default for ShadingConfig {
    fn default() -> Self {
        ShadingConfig {
            supersample: 2,
            ambient_up: 0.20,
            ambient_down: 0.28,
            lights: LightRig::Room,
            ceiling_intensity: 4.0,
            window_irradiance: 3.0,
            window_radiance: 2.0,
            smooth_normals_deg: 35.0,
            shadows: true,
            shadow_map_size: 512,
            exposure: Exposure::Auto { key: 0.18 },
            noise: Some(SensorNoise::default()),
            aperture_m: 2.5e-3,
            exposure_time_s: 1.0 / 60.0,
            highlight_shoulder: true,
            jpeg_quality: None,
        }
    }
}

impl ShadingConfig {
    /// A flat, noiseless set-up for tests and references: the given lights, no ambient, no
    /// AA, fixed unit exposure, no noise, defocus or highlight shoulder.
    pub fn flat(lights: Vec<LightSpec>) -> Self {
        ShadingConfig {
            supersample: 1,
            ambient_up: 0.0,
            ambient_down: 0.0,
            lights: LightRig::Custom(lights),
            exposure: Exposure::Fixed { scale: 1.0 },
            noise: None,
            aperture_m: 0.0,
            highlight_shoulder: false,
            ..ShadingConfig::default()
        }
    }

    fn light_key(&self) -> u64 {
        // Everything that shapes the light set-up.
        let s = serde_json::to_string(&(
            self.ambient_up,
            self.ambient_down,
            &self.lights,
            self.ceiling_intensity,
            self.window_irradiance,
            self.window_radiance,
            self.smooth_normals_deg,
            self.shadows,
            self.shadow_map_size,
        ))
        .unwrap_or_default();
        s.bytes()
            .fold(0x9E37_79B9_7F4A_7C15, |h, b| mix64(h ^ b as u64))
    }
}

/// The previous camera pose, for motion blur.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviousPose {
    /// The camera pose of the previous frame.
    pub world_from_camera: Isometry3<f64>,
    /// Time between the previous frame and this one, seconds.
    pub dt_s: f64,
}

/// Per-frame inputs of the camera model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameInfo {
    /// Session seed (noise).
    pub seed: u64,
    /// Frame index (noise).
    pub frame: u64,
    /// The previous pose, for motion blur (`None`: no motion blur). Velocity hook: the
    /// session generator knows consecutive true poses and their timestamps.
    pub previous: Option<PreviousPose>,
}

/// Scratch and caches of the RGB pass, kept in the [`crate::raster::Renderer`].
#[derive(Debug, Clone, Default)]
pub struct RgbState {
    vis: VisBuffer,
    hdr: Vec<[f32; 3]>,
    tmp: Vec<[f32; 3]>,
    b1: Vec<[f32; 3]>,
    b2: Vec<[f32; 3]>,
    depth: Vec<f32>,
    aux: Vec<f32>,
    mv: Vec<[f32; 2]>,
    scratch: Vec<Point3<f32>>,
    lights: Option<(u64, Arc<SceneCache>)>,
    /// Frames drawn through [`crate::raster::Renderer::rgb`] (its noise frame index).
    pub(crate) calls: u64,
    /// Milliseconds of the last frame per stage: visibility, shading, camera passes.
    pub(crate) timing_ms: [f64; 3],
}

/// A hash of the scene's geometry (the light cache key and the noise seed of
/// [`crate::raster::Renderer::rgb`]): per mesh its sizes, object, bounding sphere and up to
/// 16 evenly spaced vertices, so it costs microseconds even for large meshes (scenes are
/// built once and not edited in place; an edit that keeps every one of these unchanged would
/// reuse stale shadow maps).
pub fn scene_hash(scene: &Scene) -> u64 {
    let mut h = mix64(scene.meshes.len() as u64);
    let mut eat = |v: u64| h = mix64(h ^ v);
    for m in &scene.meshes {
        eat(m.triangles.len() as u64 ^ ((m.positions.len() as u64) << 32));
        eat(m.object.map_or(0, |o| o as u64 + 1) ^ ((m.radius.to_bits() as u64) << 32));
        eat(m.centre.x.to_bits() as u64 ^ ((m.centre.y.to_bits() as u64) << 32));
        eat(m.centre.z.to_bits() as u64 ^ ((m.surface.is_some() as u64) << 32));
        let n = m.positions.len();
        for i in 0..n.min(16) {
            let p = m.positions[i * n / n.min(16)];
            eat(p.x.to_bits() as u64 ^ ((p.y.to_bits() as u64) << 32));
            eat(p.z.to_bits() as u64);
        }
    }
    h
}

/// A ray–triangle hit: barycentrics `(1 − u − v, u, v)` and the ray parameter.
#[inline]
fn hit(
    d: &Vector3<f32>,
    e1: &Vector3<f32>,
    e2: &Vector3<f32>,
    s: &Vector3<f32>,
    qv: &Vector3<f32>,
) -> Option<(f32, f32, f32)> {
    let pv = d.cross(e2);
    let det = e1.dot(&pv);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    Some((s.dot(&pv) * inv, d.dot(qv) * inv, e2.dot(qv) * inv))
}

/// What the RGB pass derives once per scene: lights with their shadow maps, smooth normals.
#[derive(Debug, Clone, Default)]
pub(crate) struct SceneCache {
    pub lights: LightSetup,
    /// Per mesh, per triangle: corner normals (empty with flat normals).
    pub normals: Vec<Vec<[Vector3<f32>; 3]>>,
}

struct Frame<'a> {
    scene: &'a Scene,
    lights: &'a LightSetup,
    normals: &'a [Vec<[Vector3<f32>; 3]>],
    rot: nalgebra::Matrix3<f32>,
    eye: Point3<f32>,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
}

impl Frame<'_> {
    /// Linear radiance of triangle `tri` of mesh `mi` seen through image point `(x, y)`, and
    /// the camera-frame depth of the point.
    fn shade(&self, mi: usize, tri: usize, x: f32, y: f32) -> ([f32; 3], f32) {
        let Some(mesh) = self.scene.meshes.get(mi) else {
            return ([0.0; 3], f32::INFINITY);
        };
        let t = mesh.triangles[tri];
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let (e1, e2) = (b - a, c - a);
        let s = self.eye - a;
        let qv = s.cross(&e1);
        let dc = Vector3::new((x - self.cx) / self.fx, (y - self.cy) / self.fy, 1.0);
        let d = self.rot * dc;
        let Some((u, v, tt)) = hit(&d, &e1, &e2, &s, &qv) else {
            return ([0.0; 3], f32::INFINITY);
        };
        let p = self.eye + d * tt;
        let mut n = mesh.normals[tri];
        // The shading normal: corner normals interpolated, or the face normal.
        let mut ns = match self.normals.get(mi).and_then(|m| m.get(tri)) {
            Some(c) => {
                let w = 1.0 - u - v;
                (c[0] * w + c[1] * u + c[2] * v)
                    .try_normalize(1e-12)
                    .unwrap_or(n)
            }
            None => n,
        };
        if n.dot(&d) > 0.0 {
            n = -n;
            ns = -ns;
        }
        // Albedo.
        let albedo = match mesh
            .surface
            .as_ref()
            .and_then(|s| Some((s, s.material(tri)?)))
        {
            Some((surf, mat)) => {
                let mut alb = mat.material.albedo_linear;
                if let Some(mips) = &mat.mips {
                    let uvs = t.map(|i| surf.uvs[i as usize]);
                    let uv_at = |u: f32, v: f32| {
                        let w = 1.0 - u - v;
                        [
                            w * uvs[0][0] + u * uvs[1][0] + v * uvs[2][0],
                            w * uvs[0][1] + u * uvs[1][1] + v * uvs[2][1],
                        ]
                    };
                    let uv = uv_at(u, v);
                    let diff = |dd: Vector3<f32>| {
                        hit(&(self.rot * dd), &e1, &e2, &s, &qv).map_or([0.0; 2], |(u2, v2, _)| {
                            let q = uv_at(u2, v2);
                            [q[0] - uv[0], q[1] - uv[1]]
                        })
                    };
                    let dx = diff(dc + Vector3::new(1.0 / self.fx, 0.0, 0.0));
                    let dy = diff(dc + Vector3::new(0.0, 1.0 / self.fy, 0.0));
                    let texel = mips.sample(uv[0], uv[1], mips.lod(dx, dy));
                    for k in 0..3 {
                        alb[k] *= texel[k];
                    }
                }
                alb
            }
            None => {
                let ap = &mesh.appearance;
                let q = mesh.texture_from_world * p;
                let f = pattern(ap.pattern, ap.pattern_scale_m, &q);
                ap.colour.map(|c| c * f)
            }
        };
        // The window: emissive, with a frame.
        for l in &self.lights.dirs {
            if let Some(w) = &l.window {
                if w.mesh == mi {
                    let [lu, lv] = w.local(&p);
                    if lu.abs() < w.half[0] && lv.abs() < w.half[1] {
                        let bar = 0.03;
                        let frame = lu.abs() > w.half[0] - bar
                            || lv.abs() > w.half[1] - bar
                            || lu.abs() < 0.5 * bar;
                        if !frame {
                            let t = 0.5 + 0.5 * lv / w.half[1];
                            let sky =
                                [0, 1, 2].map(|k| w.sky[1][k] + (w.sky[0][k] - w.sky[1][k]) * t);
                            return (sky, dc.z * tt);
                        }
                    }
                }
            }
        }
        // Irradiance.
        let up = 0.5 + 0.5 * ns.y;
        let mut e = [0, 1, 2].map(|k| {
            self.lights.ambient_down[k]
                + (self.lights.ambient_up[k] - self.lights.ambient_down[k]) * up
        });
        for l in &self.lights.points {
            let to = l.pos - p;
            let d2 = to.norm_squared();
            let cos = ns.dot(&to) / d2.sqrt().max(1e-6);
            if cos <= 0.0 {
                continue;
            }
            let vis = l
                .shadow
                .as_ref()
                .map_or(1.0, |sm| sm.visibility(&l.pos, &p, &n));
            let f = cos * vis / d2.max(1e-4);
            for (ek, lk) in e.iter_mut().zip(l.intensity) {
                *ek += lk * f;
            }
        }
        for l in &self.lights.dirs {
            let cos = -ns.dot(&l.dir);
            if cos <= 0.0 {
                continue;
            }
            let mut f = cos;
            if let Some(w) = &l.window {
                // The ray back to the sun must leave through the window.
                let along = l.dir.dot(&w.normal);
                if along <= 1e-4 {
                    continue;
                }
                let s = (p - w.centre).dot(&w.normal) / along;
                if s < 0.0 {
                    continue;
                }
                let q = p - l.dir * s;
                let [lu, lv] = w.local(&q);
                let soft = 0.02 + 0.015 * s;
                let fu = ((w.half[0] - lu.abs()) / soft + 0.5).clamp(0.0, 1.0);
                let fv = ((w.half[1] - lv.abs()) / soft + 0.5).clamp(0.0, 1.0);
                f *= fu * fv;
                if f <= 0.0 {
                    continue;
                }
            }
            if let Some(sm) = &l.shadow {
                f *= sm.visibility(&p, &n);
            }
            for (ek, lk) in e.iter_mut().zip(l.irradiance) {
                *ek += lk * f;
            }
        }
        ([0, 1, 2].map(|k| albedo[k] * e[k]), dc.z * tt)
    }
}

impl RgbState {
    /// The per-scene data of `scene` under `config`, from the cache when the scene and the
    /// settings are unchanged.
    fn scene_cache(&mut self, scene: &Scene, config: &ShadingConfig) -> Arc<SceneCache> {
        let key = scene_hash(scene) ^ config.light_key();
        if let Some((k, l)) = &self.lights {
            if *k == key {
                return l.clone();
            }
        }
        let normals = if config.smooth_normals_deg > 0.0 {
            let cos = config.smooth_normals_deg.to_radians().cos();
            scene
                .meshes
                .iter()
                .map(|m| normals::corner_normals(m, cos))
                .collect()
        } else {
            Vec::new()
        };
        let l = Arc::new(SceneCache {
            lights: LightSetup::build(scene, config),
            normals,
        });
        self.lights = Some((key, l.clone()));
        l
    }

    /// Renders the RGB image of `scene` from `world_from_camera` into `out` (RGB8, resized).
    pub fn render(
        &mut self,
        scene: &Scene,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        config: &ShadingConfig,
        frame: &FrameInfo,
        out: &mut Vec<u8>,
    ) {
        let (w, h) = (k.width as usize, k.height as usize);
        out.clear();
        out.resize(3 * w * h, 0);
        if w == 0 || h == 0 {
            return;
        }
        let cache = self.scene_cache(scene, config);
        let t0 = std::time::Instant::now();
        let ss = config.supersample.clamp(1, 4) as usize;
        let sf = ss as f32;
        let pose = world_from_camera.cast::<f32>();
        let camera_from_world = pose.inverse();
        let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32);
        self.vis.reset(w * ss, h * ss);
        let cam = Pinhole {
            fx: fx * sf,
            fy: fy * sf,
            cx: cx * sf,
            cy: cy * sf,
        };
        self.vis
            .draw_scene(scene, &camera_from_world, &cam, None, &mut self.scratch);
        let t1 = std::time::Instant::now();

        // Shading, one evaluation per (pixel, triangle).
        let fr = Frame {
            scene,
            lights: &cache.lights,
            normals: &cache.normals,
            rot: pose.rotation.to_rotation_matrix().into_inner(),
            eye: Point3::from(pose.translation.vector),
            fx,
            fy,
            cx,
            cy,
        };
        self.hdr.clear();
        self.hdr.resize(w * h, [0.0; 3]);
        self.depth.clear();
        self.depth.resize(w * h, f32::INFINITY);
        let vis = &self.vis;
        let n_samples = (ss * ss) as f32;
        self.hdr
            .par_chunks_mut(w)
            .zip(self.depth.par_chunks_mut(w))
            .enumerate()
            .for_each(|(py, (row, drow))| {
                for px in 0..w {
                    // Group the pixel's samples by (mesh, triangle): at most 16 groups.
                    let mut keys = [(0u32, 0u32); 16];
                    let mut sums = [(0f32, 0f32, 0u32); 16];
                    let mut n = 0;
                    for sy in 0..ss {
                        let r = (py * ss + sy) * vis.w + px * ss;
                        for sx in 0..ss {
                            let m = vis.mesh[r + sx];
                            if m == 0 {
                                continue;
                            }
                            let key = (m, vis.tri[r + sx]);
                            let x = px as f32 + (sx as f32 + 0.5) / sf;
                            let y = py as f32 + (sy as f32 + 0.5) / sf;
                            match keys[..n].iter().position(|k| *k == key) {
                                Some(i) => {
                                    sums[i].0 += x;
                                    sums[i].1 += y;
                                    sums[i].2 += 1;
                                }
                                None => {
                                    keys[n] = key;
                                    sums[n] = (x, y, 1);
                                    n += 1;
                                }
                            }
                        }
                    }
                    let mut acc = [0f32; 3];
                    let mut zmin = f32::INFINITY;
                    for i in 0..n {
                        let (sx, sy, c) = sums[i];
                        let (m, t) = keys[i];
                        let (rad, z) =
                            fr.shade(m as usize - 1, t as usize, sx / c as f32, sy / c as f32);
                        let wgt = c as f32 / n_samples;
                        for k in 0..3 {
                            acc[k] += rad[k] * wgt;
                        }
                        zmin = zmin.min(z);
                    }
                    row[px] = acc;
                    drow[px] = zmin;
                }
            });
        let t2 = std::time::Instant::now();

        // Camera model.
        let s = post::exposure_scale(&self.hdr, w, &config.exposure);
        post::scale(&mut self.hdr, w, s);
        if let Some(prev) = &frame.previous {
            if config.exposure_time_s > 0.0 && prev.dt_s > 0.0 {
                self.motion_vectors(k, world_from_camera, prev, config.exposure_time_s);
                self.tmp.clear();
                self.tmp.resize(w * h, [0.0; 3]);
                post::motion_blur(&self.hdr, &self.mv, w, h, &mut self.tmp);
                std::mem::swap(&mut self.hdr, &mut self.tmp);
            }
        }
        if config.aperture_m > 0.0 {
            let zc = self.depth[(h / 2) * w + w / 2];
            let focus = if zc.is_finite() {
                zc.clamp(0.2, 20.0)
            } else {
                3.0
            };
            let gain = config.aperture_m * fx;
            self.aux.clear();
            self.aux.extend(self.depth.iter().map(|&z| {
                let iz = if z.is_finite() { 1.0 / z } else { 0.0 };
                gain * (iz - 1.0 / focus).abs()
            }));
            post::defocus(
                &mut self.hdr,
                &self.aux,
                w,
                h,
                &mut self.b1,
                &mut self.b2,
                &mut self.tmp,
            );
        }
        post::encode(
            &self.hdr,
            w,
            config.noise.as_ref(),
            config.highlight_shoulder,
            frame.seed,
            frame.frame,
            out,
        );
        if let Some(q) = config.jpeg_quality {
            post::jpeg_like(out, w, h, q);
        }
        let t3 = std::time::Instant::now();
        self.timing_ms = [
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            (t3 - t2).as_secs_f64() * 1e3,
        ];
    }

    /// Per-pixel motion during the exposure: the pixel's point reprojected into the previous
    /// camera, scaled by `exposure / dt`.
    fn motion_vectors(
        &mut self,
        k: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        prev: &PreviousPose,
        exposure_s: f32,
    ) {
        let (w, h) = (k.width as usize, k.height as usize);
        let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32);
        let prev_from_now = (prev.world_from_camera.inverse() * world_from_camera).cast::<f32>();
        let gain = exposure_s / prev.dt_s as f32;
        self.mv.clear();
        self.mv.resize(w * h, [0.0; 2]);
        let depth = &self.depth;
        self.mv.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, m) in row.iter_mut().enumerate() {
                let z = depth[y * w + x];
                if !z.is_finite() {
                    continue;
                }
                let (u, v) = (x as f32 + 0.5, y as f32 + 0.5);
                let p = Point3::new((u - cx) / fx * z, (v - cy) / fy * z, z);
                let q = prev_from_now * p;
                if q.z <= 1e-3 {
                    continue;
                }
                let (u2, v2) = (fx * q.x / q.z + cx, fy * q.y / q.z + cy);
                *m = [(u - u2) * gain, (v - v2) * gain];
            }
        });
    }
}

#[cfg(test)]
mod tests;
