//! `ardet objects`: persistent 3D objects of one session (spec §5.5), next to the true boxes.

use std::path::PathBuf;

use ardet_experiment::DetectorSpec;
use ardet_experiment::object_report::objects_of_session;
use ardet_experiment::output::StagedDir;

/// Options of `ardet objects`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The session folder (from `ardet synth` or `ardet import`).
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// `sim` (synthetic sessions), `onnx:MODEL.onnx` (on the session's images) or `recorded`
    /// (its detections.jsonl).
    #[arg(long, default_value = "sim", value_name = "SPEC")]
    pub detector: DetectorSpec,
    /// A scale database (TOML) replacing the shipped one.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// Print the objects as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write `objects.json`, `overlay_<frame>.png` (projected 3D boxes and ids on the frame
    /// that sees the most objects) and top_down.png into this folder (replaced whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let inputs = [args.session.as_path()];
    let staged = match &args.out {
        Some(out) => Some(StagedDir::new(out, args.force, &inputs)?),
        None => None,
    };
    let (session, report) = objects_of_session(
        &args.session,
        &args.detector,
        args.scale_db.as_deref(),
        staged.is_some(),
    )?;
    match args.json {
        true => println!("{}", serde_json::to_string_pretty(&report)?),
        false => print!("{}", report.text()),
    }
    let Some(staged) = staged else { return Ok(()) };
    let wrote = report.write_files(&session, staged.path())?;
    super::commit_and_report(staged, "ardet objects", &wrote)
}
