//! `ardet import`: real RGB-D frames with metric ground truth (the realdata folder: SUN RGB-D
//! and ScanNet slices) as ardet session folders.

use std::path::PathBuf;

use ardet_experiment::output::StagedDir;

use anyhow::Context;
use ardet_realdata::import::{ImportOptions, PointsChoice, import};
use ardet_realdata::source::Dataset;

/// Which data set(s) of the realdata folder to import.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Both data sets.
    Realdata,
    /// The SUN RGB-D frames (one session per frame).
    Sunrgbd,
    /// The ScanNet frames (one session per scan).
    Scannet,
}

/// Options of `ardet import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to import: `realdata` (both data sets), `sunrgbd` or `scannet`.
    #[arg(value_enum)]
    pub which: Which,
    /// The realdata folder (its root, holding index.json), e.g. ../shared/realdata.
    pub path: PathBuf,
    /// Output folder; one session folder per scene is written into it. Written beside it
    /// first and moved into place only when every scene succeeded.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
    /// Points per frame: `all`, or `N` sampled uniformly without replacement (a sparse
    /// VIO-like cloud).
    #[arg(long, default_value = "all", value_parser = parse_points)]
    pub points: PointsChoice,
    /// Seed of the point sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

fn parse_points(s: &str) -> Result<PointsChoice, String> {
    if s == "all" {
        return Ok(PointsChoice::All);
    }
    s.parse::<usize>()
        .map(PointsChoice::Sample)
        .map_err(|_| format!("{s:?} is neither `all` nor a number of points"))
}

/// Imports and prints one line per session written.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let which = match args.which {
        Which::Realdata => Dataset::All,
        Which::Sunrgbd => Dataset::SunRgbd,
        Which::Scannet => Dataset::ScanNet,
    };
    let options = ImportOptions {
        points: args.points,
        seed: args.seed,
    };
    let staged = StagedDir::new(&args.out, args.force, &[&args.path])?;
    let mut sessions = import(&args.path, which, options, staged.path())
        .with_context(|| format!("ardet import {}", args.path.display()))?;
    for s in &mut sessions {
        s.dir = staged.final_name(&s.dir);
    }
    staged.commit("import")?;
    for s in &sessions {
        println!("{s}");
    }
    Ok(())
}
