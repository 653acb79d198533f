//! `ardet sweep`: the ablation rerun while one sensor parameter varies (arguments and
//! printing over [`ardet_experiment::sweep`]).

use std::path::PathBuf;

use anyhow::Result;
use ardet_experiment::output::StagedDir;
use ardet_experiment::{Param, Shard, SweepOptions};

use super::ablation::DataArgs;

/// Options of `ardet sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The parameter to vary.
    #[arg(long, value_enum)]
    pub param: Param,
    /// Its values, comma separated (e.g. `0,0.01,0.02,0.05`).
    #[arg(long, value_delimiter = ',', num_args = 1.., required = true)]
    pub values: Vec<f64>,
    #[command(flatten)]
    pub data: DataArgs,
    /// Output folder: sweep.json and sweep_<param>.png (replaced whole on success).
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
    /// Run only shard K of N of the sessions (`K/N`, 1-based), every value; writes
    /// `partial.json` for `ardet merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// Runs the sweep, prints AP per configuration and value, writes the JSON and the plot.
pub fn run(args: &Args) -> Result<()> {
    let options = SweepOptions {
        param: args.param,
        values: args.values.clone(),
        data: args.data.spec(),
        shard: args.shard.unwrap_or(Shard::WHOLE),
        progress: true,
    };
    let staged = StagedDir::new(&args.out, args.force, &options.data.input_paths())?;
    let (text, wrote) = ardet_experiment::run_sweep(&options, staged.path())?;
    print!("{text}");
    super::commit_and_report(staged, "sweep", &wrote)
}
