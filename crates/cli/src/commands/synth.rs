//! `ardet synth`: generate synthetic AR sessions; `ardet synth overlay`: draw GT boxes on
//! renders; `ardet synth furniture`: write the shipped furniture meshes.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use ardet_core::View;
use ardet_session::Session;
use ardet_session::image::write_png_small;
use ardet_synth::depth::DepthConfig;
use ardet_synth::generate::{FurnitureSource, SynthConfig, WriteSummary, write_rooms};
use indicatif::{ProgressBar, ProgressStyle};

use ardet_experiment::output::StagedDir;

/// Arguments of `ardet synth`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<SynthCommand>,
    #[command(flatten)]
    generate: GenerateArgs,
}

#[derive(Debug, clap::Subcommand)]
enum SynthCommand {
    /// Draw the ground-truth boxes and labels of a session on its renders.
    ///
    /// The upright view is the original render warped by each frame's true upright affine
    /// (ardet-orient's virtual camera), with the boxes of `gt_upright.json`.
    Overlay(OverlayArgs),
    /// Write the shipped furniture meshes (OBJ) and their manifest (TOML).
    Furniture(FurnitureArgs),
}

/// Generation options.
#[derive(Debug, clap::Args)]
struct GenerateArgs {
    /// Number of rooms (one session each, written to DIR/room_NN).
    #[arg(long, default_value_t = 12, value_parser = super::parse_sessions)]
    rooms: usize,
    /// Data-set seed; room i uses a seed derived from it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder: written beside it first and moved into place only when every room
    /// succeeded, so a failure or a kill leaves the previous output whole.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace `--out` even when it holds files ardet did not write (without it such a folder
    /// is refused; an earlier ardet output is always replaced, whole, on success).
    #[arg(long)]
    force: bool,
    /// Render RGB images (PNG) too.
    #[arg(long)]
    images: bool,
    /// Frames per session: `N` or `MIN-MAX` (default 60-120).
    #[arg(long)]
    frames: Option<String>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// Furniture folder of OBJ files (default: the shipped fixtures/furniture).
    #[arg(long, conflicts_with = "assets")]
    furniture: Option<PathBuf>,
    /// A textured asset library (e.g. ../shared/assets: `index.json`, `models/<category>/...`,
    /// textures/): typed rooms (living room, bedroom, kitchen, dining room, bathroom, office)
    /// of textured models with textured floors and walls. Renders made from it must credit
    /// the library's attributions (its README / index.json).
    #[arg(long, value_name = "DIR")]
    assets: Option<PathBuf>,
    /// A real phone trajectory (ARKit/ARCore text file) that drives speed and jitter.
    #[arg(long)]
    motion: Option<PathBuf>,
    /// Worker threads, 1 to 256 (default: all cores).
    #[arg(long, value_parser = super::parse_threads)]
    threads: Option<usize>,
    /// Also write detections.jsonl: the simulated detector's output in both views (replay it
    /// with `ardet ablation --from DIR --detector recorded`).
    #[arg(long)]
    detections: bool,
    /// Also write a metric depth map per frame (depth/NNNNNN.png, 16-bit millimetres, 0 =
    /// hole), as a phone's depth sensor delivers it: ARCore's Depth API / iPhone LiDAR
    /// `sceneDepth`. It models their low resolution (160x120 for 640x480, the colour
    /// intrinsics scaled), their ~5 m range, ToF-like noise σ(z) = 5 mm + 0.005·z² m, holes
    /// at depth edges (the "flying pixels" ToF sensors drop) and 2 % random dropouts; not
    /// multipath, sunlight or material-dependent dropouts. Nothing else in a session changes.
    #[arg(long)]
    depth: bool,
    /// Depth map size `WxH` (implies --depth; default: the colour size / 4, i.e. 160x120 for
    /// 640x480 like ARCore; 256x192 is the iPhone LiDAR's).
    #[arg(long, value_name = "WxH", value_parser = |s: &str| super::parse_wxh(s, 1))]
    depth_size: Option<(u32, u32)>,
    #[command(flatten)]
    rerun: super::RerunArgs,
}

#[derive(Debug, clap::Args)]
struct OverlayArgs {
    /// Session folder (with images/ and gt_*.json).
    #[arg(long)]
    session: PathBuf,
    /// Which ground truth to draw: `original` or `upright`.
    #[arg(long, default_value_t = View::Original)]
    view: View,
    /// Output folder for the overlay PNGs (replaced whole on success).
    #[arg(long)]
    out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write (without it such a folder
    /// is refused; an earlier ardet output is always replaced, whole, on success).
    #[arg(long)]
    force: bool,
    /// Only these frames (default: all).
    #[arg(long, value_delimiter = ',')]
    frames: Vec<u64>,
}

#[derive(Debug, clap::Args)]
struct FurnitureArgs {
    /// Output folder (replaced whole on success).
    #[arg(long, default_value = "fixtures/furniture")]
    out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write (without it such a folder
    /// is refused; an earlier ardet output is always replaced, whole, on success).
    #[arg(long)]
    force: bool,
}

/// Runs `ardet synth ...`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.command {
        Some(SynthCommand::Overlay(o)) => overlay(o),
        Some(SynthCommand::Furniture(f)) => {
            let staged = StagedDir::new(&f.out, f.force, &[])?;
            let written = ardet_synth::furniture::write_fixtures(staged.path())?;
            let names: Vec<PathBuf> = written.iter().map(|p| staged.final_name(p)).collect();
            staged.commit("synth furniture")?;
            for p in names {
                println!("{}", p.display());
            }
            Ok(())
        }
        None => generate(&args.generate),
    }
}

fn parse_frames(s: &str) -> anyhow::Result<[usize; 2]> {
    let parse = |t: &str| {
        t.trim()
            .parse::<usize>()
            .with_context(|| format!("--frames {s:?}: expected N or MIN-MAX"))
    };
    Ok(match s.split_once('-') {
        Some((a, b)) => [parse(a)?, parse(b)?],
        None => {
            let n = parse(s)?;
            [n, n]
        }
    })
}

fn generate(a: &GenerateArgs) -> anyhow::Result<()> {
    let Some(target) = &a.out else {
        bail!("--out DIR is required")
    };
    let inputs: Vec<&std::path::Path> = [&a.furniture, &a.assets, &a.motion]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    let mut rec = a.rerun.open()?;
    let staged = StagedDir::new(target, a.force, &inputs)?;
    let out = staged.path();
    let mut config = SynthConfig::default();
    if let Some(f) = &a.frames {
        config.trajectory.frames = parse_frames(f)?;
    }
    config.trajectory.motion_file = a.motion.clone();
    config.render.width = a.width;
    config.render.height = a.height;
    config.render.images = a.images;
    config.depth = match a.depth_size {
        Some((w, h)) => Some(DepthConfig::sized(w, h)),
        None => a.depth.then(|| DepthConfig::quarter_of(a.width, a.height)),
    };
    if let Some(dir) = &a.furniture {
        config.furniture = FurnitureSource::Dir(dir.clone());
    }
    if let Some(dir) = &a.assets {
        config.furniture = FurnitureSource::Assets(dir.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()?;
    let bar = ProgressBar::new(a.rooms as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} rooms {pos}/{len} [{bar:30}] {elapsed_precise} eta {eta}",
        )?
        .progress_chars("=> "),
    );
    let start = Instant::now();
    let summary =
        pool.install(|| write_rooms(a.rooms, a.seed, &config, out, a.detections, &|| bar.inc(1)));
    bar.finish_and_clear();
    let WriteSummary { frames, instances } = summary?;
    if let Some(r) = &mut rec {
        ardet_experiment::rerun_log::log_written_sessions(r, out)?;
    }
    staged.commit("synth")?;
    println!(
        "{} rooms, {frames} frames, {instances} GT instances (original view) in {:.1} s -> {}",
        a.rooms,
        start.elapsed().as_secs_f64(),
        target.display()
    );
    super::finish_rerun(rec)
}

fn overlay(a: &OverlayArgs) -> anyhow::Result<()> {
    let session = Session::read(&a.session, true)?;
    let staged = StagedDir::new(&a.out, a.force, &[&a.session])?;
    let mut written = 0;
    for frame in &session.frames {
        if !a.frames.is_empty() && !a.frames.contains(&frame.index) {
            continue;
        }
        let Some(canvas) = ardet_session::draw::overlay(&session, frame, a.view)
            .with_context(|| a.session.display().to_string())?
        else {
            continue;
        };
        let name = format!("{:06}_{}.png", frame.index, a.view);
        write_png_small(&staged.path().join(name), &canvas)?;
        written += 1;
    }
    staged.commit("synth overlay")?;
    println!("{written} overlays -> {}", a.out.display());
    Ok(())
}
