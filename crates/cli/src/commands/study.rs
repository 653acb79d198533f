//! `ardet study`: measurements on real captured data. `ardet study sizes`: how well the scale
//! filter's metric size holds on real frames, per size estimator and geometry source.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use ardet_realdata::study::{self, StudyConfig};

use ardet_experiment::output::StagedDir;
use ardet_scale::ScaleDb;

/// Options of `ardet study`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub study: Study,
}

/// The studies.
#[derive(Debug, clap::Subcommand)]
pub enum Study {
    /// Metric size from the box (the paper's Eq. 1 and two alternatives) against the truth of
    /// real frames.
    ///
    /// For every annotated object of every frame of the imported sessions (`ardet import
    /// realdata ../shared/realdata --out DIR`), runs the scale filter on the object's
    /// ground-truth box in the upright view with each size estimator (paper: Eq. 1 with
    /// d = ‖loc − c‖; depth: Eq. 1 with the camera-frame depth of loc; gravity: the box-edge
    /// rays cut by the vertical plane through loc) and each geometry source (all points; N
    /// points sampled over K seeds, like a sparse VIO cloud; the depth map), and prints per
    /// data set the median and IQR of estimated/true height and width, the fraction of boxes
    /// with fewer than 3 points, and the fraction of real objects whose true size the scale
    /// database accepts. Writes study.json and sizes_scatter.png (log-log, estimated vs true)
    /// under --out.
    Sizes(SizesArgs),
}

/// Options of `ardet study sizes`.
#[derive(Debug, clap::Args)]
pub struct SizesArgs {
    /// An imported session folder, or a folder of them (with annotations.json).
    #[arg(long, value_name = "DIR", required_unless_present = "realdata")]
    pub from: Option<PathBuf>,
    /// The realdata folder itself (e.g. ../shared/realdata): import every frame with all its
    /// points into a temporary folder first (what `ardet import realdata` writes), then study
    /// it — the one-command form.
    #[arg(long, value_name = "DIR", conflicts_with = "from")]
    pub realdata: Option<PathBuf>,
    /// Sampled point counts, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "100,300,1000",
        value_name = "N,..."
    )]
    pub points: Vec<usize>,
    /// Seeds per sampled point count.
    #[arg(long, default_value_t = 50, value_name = "K")]
    pub trials: usize,
    /// Base seed of the sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A scale database (TOML) replacing the shipped one, for the "in DB" column.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// Print `{dataset: {estimator: {geometry: {"all": S, "untruncated": S}}}}` as JSON
    /// instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Output folder for study.json and sizes_scatter.png (replaced whole on success).
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs the chosen study.
pub fn run(args: &Args) -> Result<()> {
    match &args.study {
        Study::Sizes(a) => sizes(a),
    }
}

fn sizes(args: &SizesArgs) -> Result<()> {
    let db = match &args.scale_db {
        Some(path) => ScaleDb::from_toml_file(path)?,
        None => ScaleDb::shipped(),
    };
    let inputs: Vec<&std::path::Path> = [&args.from, &args.realdata, &args.scale_db]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
        .collect();
    let staged = StagedDir::new(&args.out, args.force, &inputs)?;
    let sessions = match (&args.from, &args.realdata) {
        (Some(dir), _) => study::load_sessions(dir)
            .with_context(|| format!("reading sessions from {}", dir.display()))?,
        (None, Some(realdata)) => study::import_and_load(realdata)
            .with_context(|| format!("importing {}", realdata.display()))?,
        (None, None) => bail!("give --from DIR (imported sessions) or --realdata DIR"),
    };
    let config = StudyConfig {
        samples: args.points.clone(),
        trials: args.trials,
        seed: args.seed,
        ..StudyConfig::default()
    };
    let result = study::run(&sessions, &config, &db)?;
    // Both files go to a staging folder first, so a failure leaves no half-written output.
    let json = result.write(staged.path())?;
    staged.commit("study sizes")?;
    if args.json {
        print!("{json}");
    } else {
        print!("{}", result.table());
    }
    eprintln!(
        "{} sessions, {} measurements; wrote {} and {}",
        sessions.len(),
        result.measurements.len(),
        args.out.join("study.json").display(),
        args.out.join("sizes_scatter.png").display()
    );
    Ok(())
}
