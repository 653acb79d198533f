//! `ardet merge`: the partial results of every shard of one `ardet ablation --shard` or
//! `ardet sweep --shard` run, merged into exactly the output of the unsharded run.

use std::path::PathBuf;

use anyhow::{Context, Result};
use ardet_experiment::Partial;
use ardet_experiment::output::StagedDir;

/// Options of `ardet merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The shards' output folders (each holding `partial.json`), in any order; every shard
    /// 1/N … N/N exactly once.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder: what the unsharded command writes (results.json, tables, plots, …).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
}

/// Merges and writes the report, printing what the unsharded command prints.
pub fn run(args: &Args) -> Result<()> {
    let inputs: Vec<&std::path::Path> = args.dirs.iter().map(PathBuf::as_path).collect();
    let staged = StagedDir::new(&args.out, args.force, &inputs)?;
    let parts = args
        .dirs
        .iter()
        .map(|d| Partial::read(d).with_context(|| format!("shard folder {}", d.display())))
        .collect::<Result<Vec<_>>>()?;
    let merged = Partial::merge(parts)?;
    let (text, wrote, command) = if merged.kind == "ablation" {
        let outcome = ardet_experiment::write_ablation_report(&merged, staged.path())?;
        (outcome.stdout, outcome.wrote, "ablation")
    } else {
        let (text, wrote) = ardet_experiment::write_sweep_report(&merged, staged.path())?;
        (text, wrote, "sweep")
    };
    print!("{text}");
    super::commit_and_report(staged, command, &wrote)
}
