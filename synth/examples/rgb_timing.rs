//! Per-stage timing of the RGB pass (release, one rayon thread: cost per core), 640x480, on
//! the first 40 frames of three rooms (built-in furniture, or a textured asset library);
//! optionally writes frame 5 of the first room as PNG.
//!
//! `cargo run --release -p ardet-synth --example rgb_timing [-- OUT.png [ASSETS_DIR]]`

use std::time::Instant;

use ardet_session::RgbImage;
use ardet_session::image::write_png;
use ardet_synth::generate::FurnitureSource;
use ardet_synth::raster::{Renderer, Scene};
use ardet_synth::render::{FrameInfo, PreviousPose, ShadingConfig};
use ardet_synth::room::{Room, RoomConfig};
use ardet_synth::trajectory::{TrajectoryConfig, generate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let png = std::env::args().nth(1).filter(|s| !s.is_empty());
    let source = match std::env::args().nth(2) {
        Some(dir) => FurnitureSource::Assets(dir.into()),
        None => FurnitureSource::Builtin,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let lib = source.load()?;
        let k = ardet_synth::generate::RenderConfig::default().intrinsics()?;
        let configs = [
            ("default", ShadingConfig::default()),
            (
                "no AA (1x1)",
                ShadingConfig {
                    supersample: 1,
                    ..ShadingConfig::default()
                },
            ),
            (
                "no shadows",
                ShadingConfig {
                    shadows: false,
                    ..ShadingConfig::default()
                },
            ),
            (
                "no noise/defocus",
                ShadingConfig {
                    noise: None,
                    aperture_m: 0.0,
                    ..ShadingConfig::default()
                },
            ),
            (
                "+ motion blur",
                ShadingConfig::default(),
            ),
            (
                "+ jpeg q=85",
                ShadingConfig {
                    jpeg_quality: Some(85),
                    ..ShadingConfig::default()
                },
            ),
        ];
        for (ci, (name, config)) in configs.iter().enumerate() {
            let (mut t_ids, mut t_lights, mut stages, mut t_total) = (0.0, 0.0, [0.0; 3], 0.0);
            let mut frames = 0;
            for seed in 0..3u64 {
                let room = Room::generate(seed, &lib, &RoomConfig::default())?;
                let traj = generate(seed, &room, &TrajectoryConfig::default())?;
                let scene = Scene::from_room(&room);
                let mut r = Renderer::default();
                let mut rgb = Vec::new();
                for (i, p) in traj.iter().enumerate().take(40) {
                    let pose = p.world_from_camera;
                    let t = Instant::now();
                    r.render(&scene, &k, &pose, false);
                    t_ids += t.elapsed().as_secs_f64();
                    let previous = (ci == 4 && i > 0).then(|| PreviousPose {
                        world_from_camera: traj[i - 1].world_from_camera,
                        dt_s: p.timestamp_s - traj[i - 1].timestamp_s,
                    });
                    let f = FrameInfo {
                        seed,
                        frame: i as u64,
                        previous,
                    };
                    let t = Instant::now();
                    r.rgb_with(&scene, &k, &pose, config, &f, &mut rgb);
                    let dt = t.elapsed().as_secs_f64();
                    let s = r.rgb_timing_ms();
                    if i == 0 {
                        // The first frame builds the shadow maps.
                        t_lights += dt - (s[0] + s[1] + s[2]) / 1e3;
                    } else {
                        t_total += dt;
                        for j in 0..3 {
                            stages[j] += s[j] / 1e3;
                        }
                        frames += 1;
                    }
                    if ci == 0 && seed == 0 && i == 5 {
                        if let Some(path) = &png {
                            write_png(
                                std::path::Path::new(path),
                                &RgbImage {
                                    width: k.width,
                                    height: k.height,
                                    data: rgb.clone(),
                                },
                            )?;
                        }
                    }
                }
            }
            let ms = |x: f64| 1e3 * x / frames as f64;
            println!(
                "{name:>18}: rgb {:.1} ms/frame (visibility {:.1}, shading {:.1}, camera {:.1}); id pass {:.1}; lights+shadow maps {:.0} ms/room",
                ms(t_total),
                ms(stages[0]),
                ms(stages[1]),
                ms(stages[2]),
                1e3 * t_ids / (frames + 3) as f64,
                1e3 * t_lights / 3.0
            );
        }
        Ok(())
    })
    .map_err(|e| e as Box<dyn std::error::Error>)
}
