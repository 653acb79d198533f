//! Per-stage timing of session generation (release): room + physics, trajectory, id renders,
//! ground truth, ray-cast points, RGB.
//!
//! `cargo run --release -p ardet-synth --example stage_timing`

use std::time::Instant;

use ardet_synth::furniture::FurnitureLibrary;
use ardet_synth::groundtruth::{GtConfig, GtScratch, instances};
use ardet_synth::raster::{Renderer, Scene};
use ardet_synth::rng::SynthRng;
use ardet_synth::room::{Room, RoomConfig};
use ardet_synth::trajectory::{TrajectoryConfig, generate};
use ardet_synth::vio::{RayScene, VioConfig, sample_points};
use nalgebra::{Isometry3, Point3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let lib = FurnitureLibrary::builtin();
    let k = ardet_synth::generate::RenderConfig::default().intrinsics()?;
    let (mut t_room, mut t_traj, mut t_ids, mut t_up, mut t_gt, mut t_pts, mut t_rgb) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut frames = 0;
    let now = || Instant::now();
    for seed in 0..4 {
        let t = now();
        let room = Room::generate(seed, &lib, &RoomConfig::default())?;
        t_room += t.elapsed().as_secs_f64();
        let t = now();
        let traj = generate(seed, &room, &TrajectoryConfig::default())?;
        t_traj += t.elapsed().as_secs_f64();
        let scene = Scene::from_room(&room);
        let rays = RayScene::new(&room)?;
        let mut r = Renderer::default();
        let mut scratch = GtScratch::default();
        let mut out = Vec::new();
        let mut pts = Vec::new();
        let mut rgb = Vec::new();
        let mut rng = SynthRng::new(seed);
        for p in &traj {
            let pose = p.world_from_camera;
            let c = Point3::from(pose.translation.vector);
            let t = now();
            r.render(&scene, &k, &pose, false);
            t_ids += t.elapsed().as_secs_f64();
            let t = now();
            instances(
                &r,
                &scene,
                &room,
                &c,
                &GtConfig::default(),
                &mut scratch,
                &mut out,
            );
            t_gt += t.elapsed().as_secs_f64();
            let t = now();
            let roll = ardet_synth::trajectory::true_roll(&pose);
            let up = ardet_orient::upright_view(&k, &pose, roll, ardet_orient::Canvas::Expand)?;
            r.render_within(
                &scene,
                &up.intrinsics,
                &up.world_from_virtual,
                &up.original_from_upright,
                (k.width, k.height),
            );
            t_up += t.elapsed().as_secs_f64();
            let t = now();
            pts.clear();
            sample_points(
                &mut rng,
                &VioConfig::default(),
                &rays,
                &k,
                &pose,
                &Isometry3::identity(),
                &mut pts,
            );
            t_pts += t.elapsed().as_secs_f64();
            let t = now();
            r.render(&scene, &k, &pose, true);
            r.rgb(&scene, &k, &pose, &mut rgb);
            t_rgb += t.elapsed().as_secs_f64();
            frames += 1;
        }
    }
    let ms = |x: f64| 1e3 * x / frames as f64;
    println!(
        "{frames} frames over 4 rooms: room+physics {:.1} ms/room, trajectory {:.2} ms/room",
        1e3 * t_room / 4.0,
        1e3 * t_traj / 4.0
    );
    println!(
        "per frame: ids {:.2} ms, gt {:.2} ms, upright ids {:.2} ms, points {:.2} ms, shaded render + rgb {:.2} ms",
        ms(t_ids),
        ms(t_gt),
        ms(t_up),
        ms(t_pts),
        ms(t_rgb)
    );
    Ok(())
}
