//! `ardet ablation`: the paper's ablation (Tables 1 and 2) on synthetic or recorded sessions;
//! arguments and printing over [`ardet_experiment::ablation`].

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use ardet_experiment::output::StagedDir;
use ardet_experiment::{AblationOptions, DEFAULT_SEED, DataSpec, DetectorSpec, Shard};
use ardet_scale::{GeometrySource, SizeEstimator};

/// Options of `ardet ablation`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub data: DataArgs,
    /// Output folder: results.json, the plots, and every row's COCO results. Written beside it
    /// first and moved into place only when everything succeeded, so a failure or a kill
    /// leaves the previous output whole, never a mix of old and new rows.
    #[arg(long, default_value = "out/ablation")]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write (without it such a folder
    /// is refused; an earlier ardet output is always replaced, whole, on success).
    #[arg(long)]
    pub force: bool,
    /// Also print every detection of the ALL row(s) — label, p_l, p_scale, p_map, the
    /// measured metric size and the ground truth it matches (IoU ≥ 0.5, same label: TP; else
    /// the best-overlapping object) — and write them to detections_all.tsv: what the scale
    /// filter and the map do to each of the detector's boxes (best on a few real frames).
    #[arg(long)]
    pub list_detections: bool,
    /// Also print where each row's errors go (TIDE, Bolya et al. 2020: classification,
    /// localisation, both, duplicate, background, missed, as dAP at IoU .5 and counts), and
    /// which of the baseline's errors and true positives the scale filter and the map
    /// penalise; writes tide.json.
    #[arg(long)]
    pub tide: bool,
    /// Run only shard K of N (`K/N`, 1-based): the sessions `i` with `floor(i·N/T) = K−1`
    /// of the T in all. Writes `partial.json` into `--out`; `ardet merge` of the N folders
    /// writes exactly the unsharded output. Each shard is an independent job.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Run N independent seeds (`--seed`, `--seed`+1, …; fresh synthetic rooms each) and
    /// report every row's mean AP with a 95 % interval (Student t over the seeds) and whether
    /// each module's gain has the same sign on every seed: `seeds.json`, each seed's report in
    /// `seed_<S>/`.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = super::parse_sessions)]
    pub seeds: usize,
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Where the sessions and the detector come from (shared with `ardet sweep`).
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// Number of synthetic rooms (one session each), generated in memory.
    #[arg(long, default_value_t = 12, value_parser = super::parse_sessions)]
    pub sessions: usize,
    /// Seed of the synthetic data set.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Frames per synthetic session (default: 60–120, drawn per room).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Image size of the synthetic sessions, `WIDTHxHEIGHT` (default 640x480).
    #[arg(long, value_name = "WxH", value_parser = |s: &str| super::parse_wxh(s, 16))]
    pub size: Option<(u32, u32)>,
    /// Recorded sessions instead: a session folder (with session.json) or a folder of them.
    #[arg(long, value_name = "DIR")]
    pub from: Option<PathBuf>,
    /// Synthetic sessions in typed rooms built from a textured asset library (e.g.
    /// ../shared/assets) instead of the shipped untextured furniture.
    #[arg(long, value_name = "DIR", conflicts_with = "from")]
    pub assets: Option<PathBuf>,
    /// A scale database (TOML, spec §5.2) replacing the shipped one.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// `sim` (the simulated SSD, default), `onnx:MODEL.onnx` (a real model on the renders) or
    /// `recorded` (each `--from` session's detections.jsonl, e.g. an on-device detector's).
    #[arg(long, default_value = "sim")]
    pub detector: DetectorSpec,
    /// Parameters of the simulated detector (TOML; default: the shipped calibration).
    #[arg(long, value_name = "FILE")]
    pub sim_params: Option<PathBuf>,
    /// Drop detections whose final score p is below this before scoring (default 0: keep all,
    /// as COCO AP expects). With a threshold, recall can change between rows, as in the
    /// paper's Table 2, where the app kept only boxes that survived its modules.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    pub min_score: f64,
    /// Where the scale filter takes an object's location from: `points` (the tracker's sparse
    /// points, the paper) or `depth` (each frame's metric depth image, as the ARCore Depth
    /// API or a LiDAR gives; synthetic sessions then render one, recorded sessions need one).
    #[arg(long, default_value = "points", value_name = "SOURCE")]
    pub geometry: GeometrySource,
    /// How the metric size is computed from the box: `paper` (Eq. 1, d = ‖loc − c‖),
    /// `depth` (Eq. 1 with the camera-frame depth of loc) or `gravity` (the box-edge rays cut
    /// by the vertical plane through loc). A comma-separated list, or `all`, runs every row
    /// with geometry once per estimator, side by side.
    #[arg(long, default_value = "paper", value_name = "LIST", value_parser = Estimators::parse)]
    pub size_estimator: Estimators,
}

/// `--size-estimator` as parsed (one value holding a list, so clap does not take it for a
/// repeated option).
#[derive(Debug, Clone, PartialEq)]
pub struct Estimators(pub Vec<SizeEstimator>);

impl Estimators {
    fn parse(s: &str) -> Result<Estimators, String> {
        SizeEstimator::parse_list(s).map(Estimators)
    }
}

impl DataArgs {
    /// The library's description of these options.
    pub fn spec(&self) -> DataSpec {
        DataSpec {
            sessions: self.sessions,
            seed: self.seed,
            frames: self.frames,
            size: self.size,
            from: self.from.clone(),
            assets: self.assets.clone(),
            scale_db: self.scale_db.clone(),
            detector: self.detector.clone(),
            sim_params: self.sim_params.clone(),
            min_score: self.min_score,
            geometry: self.geometry,
            size_estimators: self.size_estimator.0.clone(),
        }
    }
}

/// Runs the ablation and prints the tables.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let data = args.data.spec();
    let options = AblationOptions {
        data,
        shard: args.shard.unwrap_or(Shard::WHOLE),
        seeds: args.seeds,
        list_detections: args.list_detections,
        tide: args.tide,
        progress: true,
    };
    let mut rec = args.rerun.open()?;
    // Refused before any work when --out may not be replaced.
    let staged = StagedDir::new(&args.out, args.force, &options.data.input_paths())?;
    let outcome = ardet_experiment::run_ablation(&options, staged.path())?;
    print!("{}", outcome.stdout);
    if let Some(r) = &mut rec {
        ardet_experiment::rerun_log::log_ablation(&options, r)?;
    }
    super::commit_and_report(staged, "ablation", &outcome.wrote)?;
    eprintln!(
        "{} sessions, {} frames; total {:.1} s",
        outcome.sessions,
        outcome.frames,
        started.elapsed().as_secs_f64()
    );
    super::finish_rerun(rec)
}
