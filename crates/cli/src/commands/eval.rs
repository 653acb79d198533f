//! `ardet eval`: COCO bbox evaluation of a results file against a ground truth.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use ardet_eval::{CocoInstances, evaluate, load_results};

/// Options of `ardet eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Ground truth: a COCO instances file (images, annotations, categories).
    #[arg(long, value_name = "GT.json")]
    pub gt: PathBuf,
    /// Detections: a COCO results file `[{image_id, category_id, bbox, score}, ...]`.
    #[arg(long, value_name = "DT.json")]
    pub dt: PathBuf,
    /// Print `{"AP":…,"AP50":…,…,"ARl":…}` (full precision) instead of the 12 summary lines.
    #[arg(long)]
    pub json: bool,
}

/// Evaluates and prints to stdout.
pub fn run(args: &Args) -> anyhow::Result<()> {
    // Both files at once (the results file is itself scanned in parts); the ground truth's
    // error first where both fail, as when they were read one after the other.
    let (gt, dets) = rayon::join(|| CocoInstances::load(&args.gt), || load_results(&args.dt));
    let (gt, dets) = (gt?, dets?);
    let summary = evaluate(&gt, &dets)
        .with_context(|| args.dt.display().to_string())?
        .summary();
    let text = if args.json {
        format!("{}\n", summary.to_json_string())
    } else {
        summary.to_pycocotools_text()
    };
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}
