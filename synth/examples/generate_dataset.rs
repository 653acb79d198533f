//! Generates a data set like `ardet synth`, without the CLI (timings and quick looks):
//!
//! `cargo run --release -p ardet-synth --example generate_dataset -- ROOMS SEED OUT [--images] [FRAMES]`

use std::time::Instant;

use ardet_synth::generate::{SynthConfig, generate_dataset};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err("usage: generate_dataset ROOMS SEED OUT [--images] [FRAMES]".into());
    }
    let rooms: usize = args[1].parse()?;
    let seed: u64 = args[2].parse()?;
    let out = std::path::PathBuf::from(&args[3]);
    let mut config = SynthConfig::default();
    config.render.images = args.iter().any(|a| a == "--images");
    if let Some(n) = args.iter().skip(4).find_map(|a| a.parse::<usize>().ok()) {
        config.trajectory.frames = [n, n];
    }
    let start = Instant::now();
    let sessions = generate_dataset(rooms, seed, &config)?;
    let generated = start.elapsed().as_secs_f64();
    for (i, s) in sessions.iter().enumerate() {
        s.write(&out.join(format!("room_{i:02}")))?;
    }
    let frames: usize = sessions.iter().map(|s| s.frames.len()).sum();
    let inst: usize = sessions
        .iter()
        .filter_map(|s| s.gt_original.as_ref())
        .flatten()
        .map(|f| f.instances.len())
        .sum();
    println!(
        "{rooms} rooms, {frames} frames, {inst} instances: generated in {generated:.2} s, written in {:.2} s",
        start.elapsed().as_secs_f64() - generated
    );
    Ok(())
}
