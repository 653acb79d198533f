//! `ardet soak`: an hour of generated detections through the map and the object stage.

use ardet_experiment::soak::{SoakMinute, SoakOptions, run_soak};

/// Options of `ardet soak`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Simulated minutes at 30 fps (60 = 108,000 frames).
    #[arg(long, default_value_t = 60, value_name = "M")]
    pub minutes: u64,
    /// Capacity of the map (superpoints) and of the object stage (objects); without it both
    /// are unbounded, the paper's map.
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// Seed of the stream.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// One JSON object per minute instead of a table row.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command: one line per simulated minute, printed as soon as it is done.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let options = SoakOptions {
        minutes: args.minutes,
        budget: args.budget,
        seed: args.seed,
    };
    if !args.json {
        println!("{}", SoakMinute::TABLE_HEADER);
    }
    run_soak(&options, |m| match args.json {
        true => println!("{}", serde_json::to_string(m).unwrap_or_default()),
        false => println!("{}", m.table_row()),
    })?;
    Ok(())
}
