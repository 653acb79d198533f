use std::sync::Arc;

use ardet_core::Intrinsics;
use nalgebra::{Isometry3, Point3, Vector3};

use super::texture::SceneMaterial;
use super::*;
use crate::furniture::FurnitureLibrary;
use crate::material::{Material, Texture};
use crate::raster::{Renderer, Scene, SceneMesh, SurfaceMaterials};
use crate::room::{Appearance, Pattern, Room, RoomConfig};

fn plain(colour: [f32; 3]) -> Appearance {
    Appearance {
        colour,
        pattern: Pattern::Plain,
        pattern_scale_m: 1.0,
    }
}

/// A quad with corners `c` (two triangles 012, 023) and per-corner texture coordinates.
fn quad(
    c: [[f32; 3]; 4],
    uv: [[f32; 2]; 4],
    colour: [f32; 3],
    material: Option<Material>,
) -> SceneMesh {
    let positions = c.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
    let mut m = SceneMesh::new(
        positions,
        vec![[0, 1, 2], [0, 2, 3]],
        None,
        plain(colour),
        Isometry3::identity(),
    );
    if let Some(mat) = material {
        let has_cutout = mat.alpha_cutoff.is_some();
        m.surface = Some(SurfaceMaterials {
            uvs: uv.to_vec(),
            triangle_materials: vec![0, 0],
            materials: Arc::from(vec![SceneMaterial::new(mat)]),
            has_cutout,
        });
    }
    m
}

fn texture(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Arc<Texture> {
    let mut rgba = Vec::with_capacity((4 * w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            rgba.extend_from_slice(&f(x, y));
        }
    }
    Arc::new(Texture {
        width: w,
        height: h,
        rgba,
        source: "test".into(),
    })
}

fn textured(tex: Arc<Texture>, cutoff: Option<f32>) -> Material {
    Material {
        name: "t".into(),
        albedo_linear: [1.0; 3],
        texture: Some(tex),
        alpha_cutoff: cutoff,
    }
}

/// Unit white ambient light and nothing else: radiance = albedo.
fn unlit() -> ShadingConfig {
    ShadingConfig {
        ambient_up: 1.0,
        ambient_down: 1.0,
        ..ShadingConfig::flat(vec![])
    }
}

fn k(w: u32, h: u32) -> Intrinsics {
    Intrinsics::new(100.0, 100.0, w as f64 / 2.0, h as f64 / 2.0, w, h).unwrap()
}

fn render(scene: &Scene, k: &Intrinsics, pose: &Isometry3<f64>, c: &ShadingConfig) -> Vec<u8> {
    let mut r = Renderer::default();
    let mut out = Vec::new();
    r.rgb_with(scene, k, pose, c, &FrameInfo::default(), &mut out);
    out
}

/// A camera at `eye` looking at `target` (camera +y points down in the world).
fn look_at(eye: [f64; 3], target: [f64; 3]) -> Isometry3<f64> {
    Isometry3::face_towards(
        &Point3::from(eye),
        &Point3::from(target),
        &Vector3::new(0.0, -1.0, 0.0),
    )
}

#[test]
fn textured_quad_at_an_angle_is_sampled_perspective_correctly() {
    // A 64x64 texture whose texel (x, y) stores (4x + 2, 4y + 2): the pixel's colour gives
    // back the texture coordinate it sampled.
    let tex = texture(64, 64, |x, y| {
        [(4 * x + 2) as u8, (4 * y + 2) as u8, 0, 255]
    });
    // A 2 m x 1 m quad turned 60° about y, from z = 1.2 (left) to z = 2.9 (right).
    let (a, b) = (
        Vector3::new(-0.5f32, 0.0, 1.2),
        Vector3::new(0.5f32, 0.0, 2.932),
    );
    let c = [
        [a.x, -0.5, a.z],
        [b.x, -0.5, b.z],
        [b.x, 0.5, b.z],
        [a.x, 0.5, a.z],
    ];
    let uv = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let scene = Scene {
        meshes: vec![quad(c, uv, [1.0; 3], Some(textured(tex, None)))],
    };
    let k = k(200, 160);
    let img = render(&scene, &k, &Isometry3::identity(), &unlit());
    let (mut checked, mut affine_err) = (0, 0f32);
    for py in (10..150).step_by(4) {
        for px in (10..190).step_by(4) {
            // Analytic: the pixel ray hits the quad's plane at s ∈ [0, 1] along a → b.
            let d = Vector3::new(
                (px as f32 + 0.5 - 100.0) / 100.0,
                (py as f32 + 0.5 - 80.0) / 100.0,
                1.0,
            );
            let ab = b - a;
            // Plane through a with normal ⊥ ab and ⊥ y.
            let n = Vector3::new(-ab.z, 0.0, ab.x);
            let t = n.dot(&a) / n.dot(&d);
            let p = d * t;
            let s = (p - a).dot(&ab) / ab.norm_squared();
            let (u, v) = (s, 0.5 - p.y);
            if !(0.05..0.95).contains(&u) || !(0.05..0.95).contains(&v) {
                continue;
            }
            let o = 3 * (py * 200 + px);
            let (su, sv) = (
                (img[o] as f32 - 2.0) / 4.0 + 0.5,
                (img[o + 1] as f32 - 2.0) / 4.0 + 0.5,
            );
            let (mu, mv) = (su / 64.0, 1.0 - sv / 64.0);
            assert!(
                (mu - u).abs() < 0.012 && (mv - v).abs() < 0.012,
                "({px}, {py}): sampled ({mu}, {mv}), analytic ({u}, {v})"
            );
            // What screen-affine interpolation would give along the quad's width.
            let (xa, xb) = (100.0 * a.x / a.z + 100.0, 100.0 * b.x / b.z + 100.0);
            let affine = (px as f32 + 0.5 - xa) / (xb - xa);
            affine_err = affine_err.max((affine - u).abs());
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
    assert!(
        affine_err > 0.1,
        "the view is not oblique enough: {affine_err}"
    );
}

#[test]
fn minified_checkerboard_averages_to_grey() {
    // A 256x256 one-texel checkerboard on a quad about 40 px wide: ~6 texels per pixel.
    let tex = texture(256, 256, |x, y| {
        let v = if (x + y) % 2 == 0 { 255 } else { 0 };
        [v, v, v, 255]
    });
    let c = [
        [-0.2, -0.2, 1.0],
        [0.2, -0.2, 1.0],
        [0.2, 0.2, 1.0],
        [-0.2, 0.2, 1.0],
    ];
    let uv = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let scene = Scene {
        meshes: vec![quad(c, uv, [1.0; 3], Some(textured(tex, None)))],
    };
    let k = k(100, 100);
    let img = render(&scene, &k, &Isometry3::identity(), &unlit());
    let mut n = 0;
    for py in 35..65 {
        for px in 35..65 {
            let g = img[3 * (py * 100 + px)];
            // Linear 0.5 → sRGB 188 (aliasing would give 0 or 255).
            assert!((g as i32 - 188).abs() <= 3, "({px}, {py}): {g}");
            n += 1;
        }
    }
    assert_eq!(n, 900);
}

#[test]
fn flat_lit_half_albedo_encodes_to_srgb_188() {
    let c = [
        [-1.0, -1.0, 2.0],
        [1.0, -1.0, 2.0],
        [1.0, 1.0, 2.0],
        [-1.0, 1.0, 2.0],
    ];
    let scene = Scene {
        meshes: vec![quad(c, [[0.0; 2]; 4], [0.5; 3], None)],
    };
    let config = ShadingConfig::flat(vec![LightSpec::Directional {
        direction: [0.0, 0.0, 1.0],
        irradiance: [1.0; 3],
    }]);
    let img = render(&scene, &k(64, 48), &Isometry3::identity(), &config);
    for (i, &v) in img.iter().enumerate() {
        assert!((v as i32 - 188).abs() <= 1, "byte {i}: {v}");
    }
}

/// A floor (the quad y = 0, ±3 m) and a 0.5 m box on it, lit by a point light.
fn floor_and_box() -> (Scene, Point3<f32>) {
    let floor = quad(
        [
            [-3.0, 0.0, -3.0],
            [3.0, 0.0, -3.0],
            [3.0, 0.0, 3.0],
            [-3.0, 0.0, 3.0],
        ],
        [[0.0; 2]; 4],
        [0.6; 3],
        None,
    );
    let mut b = crate::mesh::Mesh::default();
    b.add_box([-0.25, 0.0, -0.25], [0.25, 0.5, 0.25]);
    let boxm = SceneMesh::new(
        b.positions.iter().map(|p| p.cast::<f32>()).collect(),
        b.triangles,
        Some(0),
        plain([0.6, 0.3, 0.2]),
        Isometry3::identity(),
    );
    (
        Scene {
            meshes: vec![boxm, floor],
        },
        Point3::new(0.9, 2.0, 0.3),
    )
}

#[test]
fn a_box_casts_a_shadow_on_the_floor() {
    let (scene, light) = floor_and_box();
    let config = ShadingConfig {
        ambient_up: 0.1,
        ambient_down: 0.1,
        ..ShadingConfig::flat(vec![LightSpec::Point {
            position: light.coords.into(),
            intensity: [4.0; 3],
        }])
    };
    let k = Intrinsics::new(160.0, 160.0, 80.0, 60.0, 160, 120).unwrap();
    let pose = look_at([0.0, 2.6, -2.8], [0.0, 0.0, 0.2]);
    let img = render(&scene, &k, &pose, &config);
    let mut ids = Renderer::default();
    ids.render(&scene, &k, &pose, false);
    let (mut shadow, mut lit) = (Vec::new(), Vec::new());
    let p32 = pose.cast::<f32>();
    for py in 0..120 {
        for px in 0..160 {
            let i = py * 160 + px;
            if ids.ids[i] != 2 {
                continue;
            }
            // The floor point of this pixel and whether the box hides the light from it.
            let d = p32.rotation
                * Vector3::new(
                    (px as f32 + 0.5 - 80.0) / 160.0,
                    (py as f32 + 0.5 - 60.0) / 160.0,
                    1.0,
                );
            let o = Point3::from(p32.translation.vector);
            let q = o + d * (-o.y / d.y);
            let to = light - q;
            // Slab test of the segment q → light against the box, with a 3 cm margin either way.
            let blocked = |m: f32| {
                let (mut t0, mut t1) = (0f32, 1f32);
                for (ax, (lo, hi)) in [
                    (-0.25 - m, 0.25 + m),
                    (-1.0, 0.5 + m),
                    (-0.25 - m, 0.25 + m),
                ]
                .into_iter()
                .enumerate()
                {
                    let (a, b) = ((lo - q[ax]) / to[ax], (hi - q[ax]) / to[ax]);
                    t0 = t0.max(a.min(b));
                    t1 = t1.min(a.max(b));
                }
                t0 <= t1
            };
            if (q - Point3::new(0.0, 0.0, 0.0)).norm() > 1.5 {
                continue;
            }
            let v = img[3 * i] as f32;
            if blocked(-0.03) {
                shadow.push(v);
            } else if !blocked(0.03) {
                lit.push(v);
            }
        }
    }
    assert!(
        shadow.len() > 100 && lit.len() > 300,
        "{} {}",
        shadow.len(),
        lit.len()
    );
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (ms, ml) = (mean(&shadow), mean(&lit));
    assert!(ms < 0.5 * ml, "shadow {ms} vs lit {ml}");
    let min_lit = lit.iter().copied().fold(f32::MAX, f32::min);
    let dark = shadow.iter().filter(|&&v| v < min_lit).count();
    assert!(
        dark as f32 >= 0.95 * shadow.len() as f32,
        "{dark} of {} darker than all lit ({min_lit})",
        shadow.len()
    );
}

#[test]
fn alpha_cut_out_shows_what_is_behind() {
    // Front quad at 1 m: its texture is transparent on the left half, green on the right.
    let tex = texture(8, 8, |x, _| {
        if x < 4 {
            [0, 0, 0, 0]
        } else {
            [0, 255, 0, 255]
        }
    });
    let front = quad(
        [
            [-0.3, -0.3, 1.0],
            [0.3, -0.3, 1.0],
            [0.3, 0.3, 1.0],
            [-0.3, 0.3, 1.0],
        ],
        [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        [1.0; 3],
        Some(textured(tex, Some(0.5))),
    );
    let back = quad(
        [
            [-2.0, -2.0, 2.0],
            [2.0, -2.0, 2.0],
            [2.0, 2.0, 2.0],
            [-2.0, 2.0, 2.0],
        ],
        [[0.0; 2]; 4],
        [1.0, 0.0, 0.0],
        None,
    );
    let scene = Scene {
        meshes: vec![front, back],
    };
    let k = k(100, 100);
    let img = render(&scene, &k, &Isometry3::identity(), &unlit());
    let mut ids = Renderer::default();
    ids.render(&scene, &k, &Isometry3::identity(), false);
    // The front quad spans x ∈ [20, 80): the left half is cut out.
    for py in 25..75 {
        for (px, want_id, want_rgb) in [
            (30, 2, [255, 0, 0]),
            (45, 2, [255, 0, 0]),
            (55, 1, [0, 255, 0]),
            (70, 1, [0, 255, 0]),
        ] {
            let i = py * 100 + px;
            assert_eq!(ids.ids[i], want_id, "id at ({px}, {py})");
            assert_eq!(&img[3 * i..3 * i + 3], &want_rgb, "rgb at ({px}, {py})");
        }
    }
    // Coverage of the front quad counts only kept texels: 30 x 60 pixels.
    assert_eq!(ids.coverage[0], 30 * 60);
}

/// A built-in room whose floor carries a checker texture, and a pose inside it.
fn textured_room() -> (Scene, Isometry3<f64>) {
    let lib = FurnitureLibrary::builtin();
    let room = Room::generate(3, &lib, &RoomConfig::default()).unwrap();
    let mut scene = Scene::from_room(&room);
    let tex = texture(64, 64, |x, y| {
        let v = if ((x / 8) + (y / 8)) % 2 == 0 {
            200
        } else {
            90
        };
        [v, v / 2 + 40, 60, 255]
    });
    let floor = room.objects.len();
    let m = &mut scene.meshes[floor];
    m.surface = Some(SurfaceMaterials {
        uvs: m.positions.iter().map(|p| [p.x, p.z]).collect(),
        triangle_materials: vec![0; m.triangles.len()],
        materials: Arc::from(vec![SceneMaterial::new(textured(tex, None))]),
        has_cutout: false,
    });
    let [w, _, d] = room.size_m;
    let pose = look_at([0.3 * w, 1.5, 0.25 * d], [0.6 * w, 0.5, 0.7 * d]);
    (scene, pose)
}

fn small_default() -> ShadingConfig {
    ShadingConfig {
        shadow_map_size: 128,
        ..ShadingConfig::default()
    }
}

#[test]
fn rgb_is_identical_for_one_and_two_threads() {
    let (scene, pose) = textured_room();
    let k = Intrinsics::new(80.0, 80.0, 80.0, 60.0, 160, 120).unwrap();
    let prev = PreviousPose {
        world_from_camera: pose * nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.2, 0.0),
        dt_s: 1.0,
    };
    let frame = FrameInfo {
        seed: 9,
        frame: 2,
        previous: Some(prev),
    };
    let config = ShadingConfig {
        jpeg_quality: Some(80),
        ..small_default()
    };
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| {
                let mut r = Renderer::default();
                let mut out = Vec::new();
                r.rgb_with(&scene, &k, &pose, &config, &frame, &mut out);
                out
            })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    // Not a blank image.
    let mean = one.iter().map(|&v| v as f64).sum::<f64>() / one.len() as f64;
    assert!(mean > 40.0 && mean < 220.0, "{mean}");
}

#[test]
fn noise_is_deterministic_per_seed_and_frame() {
    let (scene, pose) = textured_room();
    let k = Intrinsics::new(80.0, 80.0, 40.0, 30.0, 80, 60).unwrap();
    let config = small_default();
    let mut r = Renderer::default();
    let mut shot = |seed: u64, frame: u64| {
        let mut out = Vec::new();
        let f = FrameInfo {
            seed,
            frame,
            previous: None,
        };
        r.rgb_with(&scene, &k, &pose, &config, &f, &mut out);
        out
    };
    let a = shot(1, 5);
    assert_eq!(a, shot(1, 5));
    let b = shot(1, 6);
    let c = shot(2, 5);
    let differs = |x: &[u8], y: &[u8]| x.iter().zip(y).filter(|(p, q)| p != q).count();
    assert!(differs(&a, &b) > a.len() / 4, "{}", differs(&a, &b));
    assert!(differs(&a, &c) > a.len() / 4);
    // Noise only: the frames agree on average.
    let mean = |x: &[u8]| x.iter().map(|&v| v as f64).sum::<f64>() / x.len() as f64;
    assert!((mean(&a) - mean(&b)).abs() < 1.0);
}

#[test]
fn motion_blur_smears_a_rotating_view() {
    let (scene, pose) = textured_room();
    let k = Intrinsics::new(80.0, 80.0, 40.0, 30.0, 80, 60).unwrap();
    let config = ShadingConfig {
        noise: None,
        ..small_default()
    };
    let mut r = Renderer::default();
    let mut shot = |previous: Option<PreviousPose>| {
        let mut out = Vec::new();
        r.rgb_with(
            &scene,
            &k,
            &pose,
            &config,
            &FrameInfo {
                seed: 0,
                frame: 0,
                previous,
            },
            &mut out,
        );
        out
    };
    let sharp = shot(None);
    let still = shot(Some(PreviousPose {
        world_from_camera: pose,
        dt_s: 1.0,
    }));
    assert_eq!(sharp, still);
    // 0.6 rad/s yaw over 1/60 s: about 0.8 px at f = 80.
    let turned = shot(Some(PreviousPose {
        world_from_camera: pose * nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.6, 0.0),
        dt_s: 1.0,
    }));
    assert_ne!(sharp, turned);
    // Horizontal gradients get weaker.
    let grad = |x: &[u8]| {
        let mut g = 0u64;
        for y in 0..60 {
            for xx in 1..80 {
                g += (x[3 * (y * 80 + xx)] as i64 - x[3 * (y * 80 + xx - 1)] as i64).unsigned_abs();
            }
        }
        g
    };
    assert!(
        grad(&turned) < grad(&sharp),
        "{} vs {}",
        grad(&turned),
        grad(&sharp)
    );
}

#[test]
fn jpeg_like_compression_is_lossy_but_close() {
    let (scene, pose) = textured_room();
    let k = Intrinsics::new(80.0, 80.0, 40.0, 30.0, 80, 60).unwrap();
    let base = ShadingConfig {
        noise: None,
        ..small_default()
    };
    let a = render(&scene, &k, &pose, &base);
    let b = render(
        &scene,
        &k,
        &pose,
        &ShadingConfig {
            jpeg_quality: Some(75),
            ..base.clone()
        },
    );
    assert_ne!(a, b);
    let mad = a
        .iter()
        .zip(&b)
        .map(|(&p, &q)| (p as f64 - q as f64).abs())
        .sum::<f64>()
        / a.len() as f64;
    assert!(mad < 6.0, "{mad}");
}

#[test]
fn shadow_maps_are_built_once_per_scene() {
    let (scene, pose) = textured_room();
    let k = Intrinsics::new(80.0, 80.0, 40.0, 30.0, 80, 60).unwrap();
    let config = small_default();
    let mut r = RgbState::default();
    let mut out = Vec::new();
    r.render(&scene, &k, &pose, &config, &FrameInfo::default(), &mut out);
    let first = r.lights.as_ref().map(|(_, l)| l.clone()).unwrap();
    r.render(&scene, &k, &pose, &config, &FrameInfo::default(), &mut out);
    assert!(Arc::ptr_eq(&first, &r.lights.as_ref().unwrap().1));
    assert_eq!(first.lights.points.len(), 1);
    assert_eq!(first.lights.dirs.len(), 1);
    assert_eq!(first.normals.len(), scene.meshes.len());
}

#[test]
fn smooth_normals_remove_the_facets_of_a_cylinder() {
    // A 12-sided cylinder (30° between sides: smoothed; the caps stay hard) lit from the left.
    let mut m = crate::mesh::Mesh::default();
    m.add_frustum([0.0, -0.5, 2.0], 0.4, 0.4, 1.0, 12);
    let cyl = SceneMesh::new(
        m.positions.iter().map(|p| p.cast::<f32>()).collect(),
        m.triangles,
        Some(0),
        plain([0.8; 3]),
        Isometry3::identity(),
    );
    let scene = Scene { meshes: vec![cyl] };
    let k = k(100, 100);
    let lights = vec![LightSpec::Directional {
        direction: [1.0, 0.0, 0.3],
        irradiance: [1.0; 3],
    }];
    let scanline = |deg: f32| {
        let c = ShadingConfig {
            smooth_normals_deg: deg,
            ambient_up: 0.05,
            ambient_down: 0.05,
            ..ShadingConfig::flat(lights.clone())
        };
        let img = render(&scene, &k, &Isometry3::identity(), &c);
        (33..67)
            .map(|x| img[3 * (50 * 100 + x)] as i32)
            .collect::<Vec<_>>()
    };
    let max_step = |v: &[i32]| v.windows(2).map(|w| (w[1] - w[0]).abs()).max().unwrap();
    let (flat, smooth) = (scanline(0.0), scanline(35.0));
    assert!(
        max_step(&smooth) * 3 < max_step(&flat),
        "{smooth:?} vs {flat:?}"
    );
}
