//! The depth sensor model: a metric depth map per frame like the one a phone's depth API
//! delivers (ARCore's Depth API, ARKit's LiDAR `sceneDepth`), registered to the colour camera.
//!
//! # The model
//!
//! - **Resolution and intrinsics.** Phones deliver depth far below the colour resolution:
//!   ARCore's Depth API gives 160x120 on most devices (a quarter of a 640x480 camera image
//!   per axis; other camera configurations give e.g. 160x90), the iPhone/iPad LiDAR
//!   `sceneDepth` gives 256x192. The depth camera shares the colour camera's pose; its
//!   intrinsics are the colour `K` scaled by `s_x = w_d / W`, `s_y = h_d / H` (`fx·s_x`,
//!   `cx·s_x`, …), exact in the corner-origin pixel convention (`x' = x·s`).
//! - **Sampling.** The noise-free depth of depth pixel `(u, v)` is the depth of the colour
//!   render at the colour pixel that contains the depth pixel's centre mapped back by the
//!   inverse scale, `((u + ½)/s_x, (v + ½)/s_y)` (the nearest colour pixel; a centre on a
//!   colour pixel boundary takes the right/lower pixel): `z = 1 / inv_depth` of the
//!   rasteriser's z-buffer ([`crate::raster::Renderer::inv_depth`]), a hole where nothing was
//!   drawn. The colour render's depth buffer is reused: no extra render.
//! - **Flying pixels.** A ToF pixel straddling a depth discontinuity mixes the returns of
//!   both surfaces and reports a depth in between ("flying pixels"); sensors and depth APIs
//!   drop them (ARKit's `confidenceMap` is low there, ARCore's raw depth has low
//!   confidence). A depth pixel whose 3x3 neighbourhood in the map's own noise-free depth
//!   spans a relative jump `(max − min) / min > edge_jump`, or touches a pixel where nothing
//!   was drawn, is a hole.
//! - **Range.** Pixels farther than `max_range_m` (noise-free depth) are holes: the iPhone
//!   LiDAR's range is about 5 m, ARCore's depth is specified for 0–8 m with its best
//!   accuracy up to about 5 m.
//! - **Random dropouts.** A fraction `dropout` of the remaining pixels are holes: the
//!   low-confidence pixels every real map has, drawn independently per pixel.
//! - **Noise.** Gaussian with `σ(z) = sigma0_m + sigma_k_per_m · z²`: a floor at short range
//!   plus the quadratic growth of both ToF (the returned signal falls as `1/z²`) and
//!   triangulated depth (ARCore's depth from motion, whose error grows as `z²/baseline`). The
//!   noisy value is clamped to at least 1 mm, so noise never turns a pixel into a hole.
//! - **Quantisation.** Values are rounded to whole millimetres, as ARCore's `DEPTH16` images
//!   deliver them and as `ardet_session` stores them (16-bit PNG), so a map written and
//!   read back equals the one in memory.
//!
//! Noise and dropouts are a pure function of (session seed, frame index, pixel): each frame
//! draws from its own [`SynthRng::derive`] stream ([`frame_rng`]), every pixel draws the same
//! number of values whatever its fate, in row-major order, so the bytes do not depend on the
//! thread count, and changing one parameter (the range, the edge threshold) does not reshuffle
//! the noise of unaffected pixels. The depth streams are separate from the VIO stream, so
//! turning depth on changes nothing else in a session.
//!
//! # What it does not model
//!
//! Multipath interference (concave corners reading too far), sunlight saturation outdoors,
//! material-dependent dropouts and biases (black, specular, transparent surfaces), the
//! temporal smoothing and hole filling of ARCore's full (non-raw) depth, per-pixel confidence
//! maps, motion blur, and a depth camera offset from the colour camera (real LiDAR and ToF
//! maps are delivered already registered to the colour camera, as here).

use ardet_core::Intrinsics;

use crate::error::{Result, config_err};
use crate::rng::SynthRng;
use ardet_session::DepthMap;
use ardet_session::image::depth_to_mm;

/// Base of the per-frame random streams: frame `i` uses stream `DEPTH_STREAM + i` of the
/// session seed (far from the small stream numbers of the room, trajectory and VIO models).
pub const DEPTH_STREAM: u64 = 0x4445_5054_4800_0000;

/// Smallest depth a noisy pixel may report, metres (1 mm: the PNG's smallest non-hole value).
pub const MIN_DEPTH_M: f64 = 0.001;

/// Every parameter of the depth sensor model, with its default's rationale.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct DepthConfig {
    /// Depth map width, pixels (160: ARCore's Depth API delivers 160x120 for a 640x480
    /// camera image, a quarter per axis; iPhone LiDAR `sceneDepth` is 256x192).
    pub width: u32,
    /// Depth map height, pixels (120: ARCore's 160x120, the 4:3 of the default render).
    pub height: u32,
    /// Noise floor `σ0`, metres (0.005: ToF and LiDAR phones reach a few millimetres to a
    /// centimetre at arm's length).
    pub sigma0_m: f64,
    /// Quadratic noise growth `k` in `σ(z) = σ0 + k·z²`, 1/metres (0.005: σ ≈ 1 cm at 1 m,
    /// 2.5 cm at 2 m, 13 cm at 5 m — the 1–3 % relative error reported for phone depth at room
    /// scale, growing with distance as the ToF return weakens).
    pub sigma_k_per_m: f64,
    /// Farthest depth measured, metres (5.0: the iPhone LiDAR's ~5 m range; ARCore's depth is
    /// most accurate up to ~5 m); farther pixels are holes.
    pub max_range_m: f64,
    /// Relative depth span in a pixel's 3x3 neighbourhood above which it is a hole (0.1 =
    /// 10 %: mixed "flying" pixels at depth discontinuities, which ToF sensors drop).
    pub edge_jump: f64,
    /// Fraction of pixels dropped at random (0.02: the scattered low-confidence pixels of
    /// real maps on dark, shiny or grazing surfaces).
    pub dropout: f64,
}

impl Default for DepthConfig {
    fn default() -> Self {
        DepthConfig {
            width: 160,
            height: 120,
            sigma0_m: 0.005,
            sigma_k_per_m: 0.005,
            max_range_m: 5.0,
            edge_jump: 0.1,
            dropout: 0.02,
        }
    }
}

impl DepthConfig {
    /// The default sensor at `width × height` pixels.
    pub fn sized(width: u32, height: u32) -> DepthConfig {
        DepthConfig {
            width,
            height,
            ..DepthConfig::default()
        }
    }

    /// The default sensor at a quarter of a colour camera's size per axis (at least 1 pixel),
    /// like ARCore's Depth API (160x120 for 640x480).
    pub fn quarter_of(width: u32, height: u32) -> DepthConfig {
        DepthConfig::sized((width / 4).max(1), (height / 4).max(1))
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(config_err(
                "depth.width/height",
                format!("{}x{}: need 1–8192", self.width, self.height),
            ));
        }
        for (f, v) in [
            ("depth.sigma0_m", self.sigma0_m),
            ("depth.sigma_k_per_m", self.sigma_k_per_m),
            ("depth.edge_jump", self.edge_jump),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(f, format!("{v}: need finite ≥ 0")));
            }
        }
        if !(self.max_range_m.is_finite() && self.max_range_m > 0.0 && self.max_range_m <= 65.0) {
            return Err(config_err(
                "depth.max_range_m",
                format!("{}: need (0, 65] (16-bit millimetres)", self.max_range_m),
            ));
        }
        if !(0.0..=1.0).contains(&self.dropout) {
            return Err(config_err(
                "depth.dropout",
                format!("{}: need [0, 1]", self.dropout),
            ));
        }
        Ok(())
    }

    /// The noise standard deviation at depth `z_m`: `σ0 + k·z²`, metres.
    pub fn sigma_m(&self, z_m: f64) -> f64 {
        self.sigma0_m + self.sigma_k_per_m * z_m * z_m
    }

    /// The depth camera's intrinsics `K_d`: the colour `K` scaled by `width / W` and
    /// `height / H` (focal lengths and principal point), with this map's size.
    pub fn intrinsics(&self, colour: &Intrinsics) -> Result<Intrinsics> {
        let sx = self.width as f64 / colour.width as f64;
        let sy = self.height as f64 / colour.height as f64;
        Ok(Intrinsics::new(
            colour.fx * sx,
            colour.fy * sy,
            colour.cx * sx,
            colour.cy * sy,
            self.width,
            self.height,
        )?)
    }
}

/// The random stream of frame `frame_index` of the session with seed `seed`.
pub fn frame_rng(seed: u64, frame_index: u64) -> SynthRng {
    SynthRng::derive(seed, DEPTH_STREAM.wrapping_add(frame_index))
}

/// The colour pixel (column or row) nearest to the centre of depth pixel `i` of `n_depth`,
/// for a colour image of `n_colour`: `⌊(i + ½) · n_colour / n_depth⌋`, in exact integers.
fn nearest_colour(i: u32, n_depth: u32, n_colour: u32) -> usize {
    let x = (2 * i as u64 + 1) * n_colour as u64 / (2 * n_depth as u64);
    (x as usize).min(n_colour as usize - 1)
}

/// The noise-free depth at `size = (w_d, h_d)` sampled from a colour-resolution
/// inverse-depth buffer (`colour_size`, row-major, `1/z`, `0` = nothing drawn): each depth
/// pixel takes the depth of the colour pixel containing its centre; `0` where nothing was
/// drawn. `out` is resized to `w_d · h_d`.
///
/// # Panics
/// When `inv_depth` is shorter than `colour_size` implies.
pub fn sample_depth(
    inv_depth: &[f32],
    colour_size: (u32, u32),
    size: (u32, u32),
    out: &mut Vec<f32>,
) {
    let (cw, ch) = colour_size;
    let (w, h) = size;
    out.clear();
    out.reserve(w as usize * h as usize);
    if cw == 0 || ch == 0 {
        out.resize(w as usize * h as usize, 0.0);
        return;
    }
    let cols: Vec<usize> = (0..w).map(|u| nearest_colour(u, w, cw)).collect();
    for v in 0..h {
        let row = nearest_colour(v, h, ch) * cw as usize;
        out.extend(cols.iter().map(|&c| {
            let inv = inv_depth[row + c];
            if inv > 0.0 { 1.0 / inv } else { 0.0 }
        }));
    }
}

/// Whether depth pixel `(u, v)` of the noise-free map `clean` (`w x h`) is at a depth edge:
/// its 3x3 neighbourhood (clipped to the image) touches a pixel with no depth, or spans a
/// relative jump `(max − min) / min > edge_jump`.
fn at_edge(clean: &[f32], w: usize, h: usize, u: usize, v: usize, edge_jump: f64) -> bool {
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for y in v.saturating_sub(1)..=(v + 1).min(h - 1) {
        for &z in &clean[y * w + u.saturating_sub(1)..=y * w + (u + 1).min(w - 1)] {
            if z <= 0.0 {
                return true;
            }
            lo = lo.min(z);
            hi = hi.max(z);
        }
    }
    (hi - lo) as f64 > edge_jump * lo as f64
}

/// Applies the sensor model to a noise-free map `clean` (`w x h`, `0` = nothing drawn) into
/// `out`: edge holes, range holes, random dropouts, Gaussian noise `σ(z)`, millimetre
/// quantisation. Every pixel draws one uniform (dropout) and one normal (noise) from `rng`
/// in row-major order, whatever its fate.
///
/// # Panics
/// When `clean.len() != w · h`.
pub fn apply_sensor(
    config: &DepthConfig,
    clean: &[f32],
    (w, h): (u32, u32),
    rng: &mut SynthRng,
    out: &mut Vec<f32>,
) {
    let (w, h) = (w as usize, h as usize);
    assert_eq!(clean.len(), w * h, "depth buffer size");
    out.clear();
    out.reserve(w * h);
    for v in 0..h {
        for u in 0..w {
            let drop = rng.uniform() < config.dropout;
            let n = rng.normal();
            let z = clean[v * w + u] as f64;
            let hole = z <= 0.0
                || z > config.max_range_m
                || drop
                || at_edge(clean, w, h, u, v, config.edge_jump);
            out.push(if hole {
                0.0
            } else {
                let noisy = (z + config.sigma_m(z) * n).max(MIN_DEPTH_M);
                depth_to_mm(noisy as f32) as f32 / 1000.0
            });
        }
    }
}

/// The depth sensor of a session: reusable buffers (no allocation per frame once sized but
/// the returned map's own buffer).
#[derive(Debug, Clone, Default)]
pub struct DepthSensor {
    clean: Vec<f32>,
}

impl DepthSensor {
    /// The depth map of frame `frame_index` of the session with seed `seed`, from the
    /// colour render's inverse-depth buffer (`inv_depth`, at the size of `colour`, e.g.
    /// [`crate::raster::Renderer::inv_depth`] after [`crate::raster::Renderer::render`]).
    pub fn capture(
        &mut self,
        config: &DepthConfig,
        colour: &Intrinsics,
        inv_depth: &[f32],
        seed: u64,
        frame_index: u64,
    ) -> Result<DepthMap> {
        let kd = config.intrinsics(colour)?;
        let n_colour = colour.width as usize * colour.height as usize;
        if inv_depth.len() != n_colour {
            return Err(config_err(
                "depth",
                format!(
                    "inverse-depth buffer holds {} values, the {}x{} colour image needs {n_colour}",
                    inv_depth.len(),
                    colour.width,
                    colour.height
                ),
            ));
        }
        let size = (kd.width, kd.height);
        sample_depth(
            inv_depth,
            (colour.width, colour.height),
            size,
            &mut self.clean,
        );
        let mut data_m = Vec::new();
        apply_sensor(
            config,
            &self.clean,
            size,
            &mut frame_rng(seed, frame_index),
            &mut data_m,
        );
        Ok(DepthMap {
            intrinsics: kd,
            data_m,
        })
    }

    /// The noise-free depth of the last [`DepthSensor::capture`] (metres, `0` where nothing
    /// was drawn; before edge, range and dropout holes).
    pub fn clean(&self) -> &[f32] {
        &self.clean
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{FurnitureSource, SynthConfig, generate_dataset};
    use crate::raster::{Renderer, Scene, SceneMesh};
    use crate::room::{Appearance, Pattern};
    use nalgebra::{Isometry3, Point3, Vector3};

    /// A quad (two triangles) with corners `c`, as a scene mesh.
    fn quad(c: [[f32; 3]; 4], object: Option<u32>) -> SceneMesh {
        let positions: Vec<Point3<f32>> = c.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let triangles = vec![[0, 1, 2], [0, 2, 3]];
        let n = (positions[1] - positions[0])
            .cross(&(positions[2] - positions[0]))
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::zeros);
        let centre =
            Point3::from(positions.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0);
        let radius = positions
            .iter()
            .map(|p| (p - centre).norm())
            .fold(0.0, f32::max);
        SceneMesh {
            positions,
            triangles,
            normals: vec![n, n],
            object,
            appearance: Appearance {
                colour: [0.5; 3],
                pattern: Pattern::Plain,
                pattern_scale_m: 1.0,
            },
            texture_from_world: Isometry3::identity(),
            centre,
            radius,
            surface: None,
        }
    }

    /// A fronto-parallel, nearly square quad at depth `z`, half-size about `half`. Its
    /// corners are a little irregular: the rasteriser's incremental edge functions can leave
    /// a one-pixel crack along a shared edge that runs exactly through pixel centres (as the
    /// diagonal of a centred square does), which would show up as holes here.
    fn square(z: f32, half: f32, object: Option<u32>) -> SceneMesh {
        quad(
            [
                [-half * 1.013, -half * 0.991, z],
                [half * 0.987, -half * 1.007, z],
                [half * 1.011, half * 0.993, z],
                [-half * 0.989, half * 1.009, z],
            ],
            object,
        )
    }

    fn colour_k(w: u32, h: u32) -> Intrinsics {
        let f = 0.5 * w as f64 / (32.5f64).to_radians().tan();
        Intrinsics::new(f, f, 0.5 * w as f64, 0.5 * h as f64, w, h).unwrap()
    }

    fn noise_free() -> DepthConfig {
        DepthConfig {
            sigma0_m: 0.0,
            sigma_k_per_m: 0.0,
            dropout: 0.0,
            ..DepthConfig::default()
        }
    }

    fn capture(scene: &Scene, k: &Intrinsics, config: &DepthConfig) -> (DepthMap, Vec<f32>) {
        let mut r = Renderer::default();
        r.render(scene, k, &Isometry3::identity(), false);
        let mut sensor = DepthSensor::default();
        let map = sensor.capture(config, k, &r.inv_depth, 5, 0).unwrap();
        (map, sensor.clean().to_vec())
    }

    #[test]
    fn defaults_are_valid_and_intrinsics_scale_exactly() {
        let c = DepthConfig::default();
        c.validate().unwrap();
        let k = colour_k(640, 480);
        let kd = c.intrinsics(&k).unwrap();
        assert_eq!((kd.width, kd.height), (160, 120));
        assert_eq!(
            (kd.fx, kd.fy, kd.cx, kd.cy),
            (k.fx / 4.0, k.fy / 4.0, 80.0, 60.0)
        );
        // x' = x·s: a point projecting to colour pixel coordinate x projects to x/4.
        let p = Point3::new(0.37, -0.21, 2.3);
        let (a, b) = (k.project(&p).unwrap(), kd.project(&p).unwrap());
        assert!((a.x / 4.0 - b.x).abs() < 1e-12 && (a.y / 4.0 - b.y).abs() < 1e-12);
        for bad in [
            DepthConfig {
                width: 0,
                ..c.clone()
            },
            DepthConfig {
                dropout: 1.5,
                ..c.clone()
            },
            DepthConfig {
                sigma0_m: f64::NAN,
                ..c.clone()
            },
            DepthConfig {
                max_range_m: 0.0,
                ..c.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn nearest_colour_pixel_contains_the_depth_pixel_centre() {
        // 4x: the centre (u + ½)·4 = 4u + 2 lies on a boundary and takes pixel 4u + 2.
        assert_eq!(
            (0..4)
                .map(|u| nearest_colour(u, 160, 640))
                .collect::<Vec<_>>(),
            [2, 6, 10, 14]
        );
        // 3x: centres coincide.
        assert_eq!(nearest_colour(5, 32, 96), 16);
        // Upsampling works too, and the last pixel stays inside.
        assert_eq!(nearest_colour(9, 10, 5), 4);
        assert_eq!(nearest_colour(0, 10, 5), 0);
    }

    #[test]
    fn noise_free_depth_of_a_tilted_plane_is_analytic() {
        // A plane tilted about both axes, filling the view: n·X = d in the camera frame.
        let n = Vector3::new(0.25f64, -0.35, 1.0);
        let d = 2.0f64;
        // Corners of a big quad on the plane: z = (d − n_x x − n_y y) / n_z.
        let z_of = |x: f64, y: f64| (d - n.x * x - n.y * y) / n.z;
        let c = [[-4.1, -3.7], [4.3, -3.9], [3.8, 4.2], [-3.9, 4.05]]
            .map(|[x, y]: [f64; 2]| [x as f32, y as f32, z_of(x, y) as f32]);
        let scene = Scene {
            meshes: vec![quad(c, None)],
        };
        // 3x downsampling: depth pixel centres coincide with colour pixel centres, so the
        // sampled depth is the plane's depth along the depth pixel's own ray.
        let k = colour_k(96, 72);
        let config = DepthConfig {
            width: 32,
            height: 24,
            ..noise_free()
        };
        let (map, clean) = capture(&scene, &k, &config);
        let kd = map.intrinsics;
        let mut valid = 0;
        for v in 0..kd.height {
            for u in 0..kd.width {
                let ray = Vector3::new(
                    (u as f64 + 0.5 - kd.cx) / kd.fx,
                    (v as f64 + 0.5 - kd.cy) / kd.fy,
                    1.0,
                );
                let want = d / n.dot(&ray);
                let i = (v * kd.width + u) as usize;
                let got = clean[i] as f64;
                assert!(
                    (got - want).abs() < 1e-5 * want,
                    "({u}, {v}): {got} vs {want}"
                );
                // The smooth plane has no edges, no holes (range 5 m covers it).
                if want < config.max_range_m {
                    let z = map.data_m[i] as f64;
                    assert!(
                        z > 0.0 && (z - want).abs() <= 0.0005 + 1e-5,
                        "{z} vs {want}"
                    );
                    valid += 1;
                }
            }
        }
        assert!(valid > 32 * 24 / 2, "{valid}");

        // The default 4x ratio: the sampled colour pixel's centre is half a colour pixel off
        // the depth pixel's centre, so the plane's depth there (its own ray) is exact.
        let k = colour_k(128, 96);
        let config = DepthConfig {
            width: 32,
            height: 24,
            ..noise_free()
        };
        let (_, clean) = capture(&scene, &k, &config);
        for v in 0..24u32 {
            for u in 0..32u32 {
                let (x, y) = (
                    nearest_colour(u, 32, 128) as f64 + 0.5,
                    nearest_colour(v, 24, 96) as f64 + 0.5,
                );
                let ray = Vector3::new((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0);
                let want = d / n.dot(&ray);
                let got = clean[(v * 32 + u) as usize] as f64;
                assert!(
                    (got - want).abs() < 1e-5 * want,
                    "({u}, {v}): {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn sigma_grows_with_distance_as_specified() {
        let config = DepthConfig {
            dropout: 0.0,
            max_range_m: 10.0,
            ..DepthConfig::default()
        };
        let (w, h) = (320u32, 240u32);
        let mut sds = Vec::new();
        for (i, z) in [0.5f32, 1.0, 2.0, 4.0].into_iter().enumerate() {
            let clean = vec![z; (w * h) as usize];
            let mut out = Vec::new();
            apply_sensor(
                &config,
                &clean,
                (w, h),
                &mut frame_rng(3, i as u64),
                &mut out,
            );
            // A constant map has no edges (the neighbourhood is clipped at the border).
            assert!(out.iter().all(|&x| x > 0.0));
            let n = out.len() as f64;
            let mean = out.iter().map(|&x| x as f64 - z as f64).sum::<f64>() / n;
            let var = out
                .iter()
                .map(|&x| (x as f64 - z as f64 - mean).powi(2))
                .sum::<f64>()
                / n;
            let want = config.sigma_m(z as f64);
            // Millimetre rounding adds 1/12 mm² of variance.
            let sd = (var - 1e-6 / 12.0).sqrt();
            assert!(
                mean.abs() < 4.0 * want / n.sqrt() + 1e-4,
                "z {z}: mean {mean}"
            );
            assert!((sd / want - 1.0).abs() < 0.02, "z {z}: sd {sd} vs {want}");
            sds.push(sd);
        }
        assert!(sds.windows(2).all(|p| p[1] > p[0]), "{sds:?}");
        // σ(4 m) / σ(1 m) = (0.005 + 0.08) / (0.005 + 0.005).
        assert!((sds[3] / sds[1] - 8.5).abs() < 0.3, "{sds:?}");
    }

    #[test]
    fn edges_of_an_object_in_front_of_a_wall_are_holes() {
        let k = colour_k(640, 480);
        let scene = Scene {
            meshes: vec![square(1.0, 0.25, Some(0)), square(3.0, 10.0, None)],
        };
        let config = noise_free();
        let (map, clean) = capture(&scene, &k, &config);
        let (w, h) = (160usize, 120usize);
        let (mut edges, mut inside) = (0, 0);
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let mut near = false;
                let mut far = false;
                for y in v.saturating_sub(1)..=(v + 1).min(h - 1) {
                    for x in u.saturating_sub(1)..=(u + 1).min(w - 1) {
                        let z = clean[y * w + x];
                        near |= (z - 1.0).abs() < 1e-3;
                        far |= (z - 3.0).abs() < 1e-3;
                    }
                }
                assert!(near || far);
                if near && far {
                    assert_eq!(map.data_m[i], 0.0, "edge ({u}, {v}) not a hole");
                    edges += 1;
                } else {
                    let want = if near { 1.0 } else { 3.0 };
                    assert_eq!(map.data_m[i], want, "({u}, {v})");
                    inside += 1;
                }
            }
        }
        // The square spans ~±0.25·125.6 = ±31 depth pixels: a ring of ~4 · 63 · 2 pixels.
        assert!((400..=600).contains(&edges), "{edges}");
        assert!(inside > w * h - 600);
        // A 5 % jump (wall at 1.05 m behind the object) is below the 10 % threshold.
        let scene = Scene {
            meshes: vec![square(1.0, 0.25, Some(0)), square(1.05, 10.0, None)],
        };
        let (map, _) = capture(&scene, &k, &config);
        assert!(map.data_m.iter().all(|&z| z > 0.0));
    }

    #[test]
    fn pixels_beyond_max_range_are_holes() {
        let k = colour_k(640, 480);
        // An object at 2 m in front of a wall at 6 m: the wall is out of range.
        let scene = Scene {
            meshes: vec![square(2.0, 0.5, Some(0)), square(6.0, 30.0, None)],
        };
        let (map, clean) = capture(&scene, &k, &noise_free());
        let mut n_far = 0;
        for (&z, &c) in map.data_m.iter().zip(&clean) {
            if c > 5.0 {
                assert_eq!(z, 0.0);
                n_far += 1;
            } else if z > 0.0 {
                assert_eq!(z, 2.0);
            }
        }
        assert!(n_far > 160 * 120 / 2, "{n_far}");
        assert!(map.data_m.iter().filter(|&&z| z == 2.0).count() > 40 * 40);
        // Nothing drawn at all: every pixel a hole.
        let (map, _) = capture(&Scene::default(), &k, &DepthConfig::default());
        assert!(map.data_m.iter().all(|&z| z == 0.0));
    }

    #[test]
    fn dropout_fraction_is_as_configured() {
        let config = DepthConfig {
            dropout: 0.1,
            ..DepthConfig::default()
        };
        let clean = vec![1.5f32; 200 * 200];
        let mut out = Vec::new();
        apply_sensor(&config, &clean, (200, 200), &mut frame_rng(1, 0), &mut out);
        let holes = out.iter().filter(|&&z| z == 0.0).count() as f64 / out.len() as f64;
        assert!((holes - 0.1).abs() < 0.006, "{holes}");
        // Another frame draws other noise; the same frame the same.
        let mut again = Vec::new();
        apply_sensor(
            &config,
            &clean,
            (200, 200),
            &mut frame_rng(1, 0),
            &mut again,
        );
        assert_eq!(out, again);
        apply_sensor(
            &config,
            &clean,
            (200, 200),
            &mut frame_rng(1, 1),
            &mut again,
        );
        assert_ne!(out, again);
    }

    fn small_depth_config() -> SynthConfig {
        let mut c = SynthConfig {
            furniture: FurnitureSource::Builtin,
            depth: Some(DepthConfig {
                width: 80,
                height: 60,
                ..DepthConfig::default()
            }),
            ..SynthConfig::default()
        };
        c.trajectory.frames = [3, 3];
        c.render.width = 160;
        c.render.height = 120;
        c
    }

    #[test]
    fn same_seed_same_depth_with_one_and_two_threads()
    -> std::result::Result<(), Box<dyn std::error::Error>> {
        let config = small_depth_config();
        let mut runs = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            runs.push(pool.install(|| generate_dataset(3, 21, &config))?);
        }
        assert_eq!(runs[0], runs[1]);
        for s in &runs[0] {
            for f in &s.frames {
                let d = f.depth.as_ref().unwrap();
                assert_eq!((d.intrinsics.width, d.intrinsics.height), (80, 60));
                assert_eq!(d.data_m.len(), 80 * 60);
                let valid = d.data_m.iter().filter(|&&z| z > 0.0).count();
                assert!(valid > 80 * 60 / 3, "{valid}");
                assert_eq!(
                    f.depth_path.as_deref(),
                    Some(&*ardet_session::depth_file_name(f.index))
                );
            }
        }
        // Written and read back: the same maps (millimetre quantisation happens in memory).
        let tmp = tempfile::tempdir()?;
        runs[0][0].write(tmp.path())?;
        let back = ardet_session::Session::read(tmp.path(), false)?;
        for (a, b) in back.frames.iter().zip(&runs[0][0].frames) {
            assert_eq!(a.depth, b.depth);
            assert_eq!(a.depth_path, b.depth_path);
        }
        Ok(())
    }
}
