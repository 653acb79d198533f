//! `ardet ablation`: the paper's ablation (Tables 1 and 2) on synthetic or recorded sessions.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use ardet::paper::Modules;
use ardet_eval::report::Report;
use ardet_scale::ScaleDb;
use ardet_synth::detections::RecordedDetections;
use ardet_synth::generate::{SynthConfig, generate_dataset};
use ardet_synth::session::Session;
use ardet_synth::sim_detector::SimDetectorParams;

use crate::ablation::{AblationSetup, DetectorChoice, run_rows, score_rows};

/// The seed of the default data set (the reporting seed; the simulated detector is calibrated
/// on other seeds).
pub const DEFAULT_SEED: u64 = 0;

/// Options of `ardet ablation`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub data: DataArgs,
    /// Output folder: results.json, the plots, and every row's COCO results.
    #[arg(long, default_value = "out/ablation")]
    pub out: PathBuf,
}

/// Where the sessions and the detector come from (shared with `ardet sweep`).
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// Number of synthetic rooms (one session each), generated in memory.
    #[arg(long, default_value_t = 12)]
    pub sessions: usize,
    /// Seed of the synthetic data set.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Frames per synthetic session (default: 60–120, drawn per room).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Image size of the synthetic sessions, `WIDTHxHEIGHT` (default 640x480).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Recorded sessions instead: a session folder (with session.json) or a folder of them.
    #[arg(long, value_name = "DIR")]
    pub from: Option<PathBuf>,
    /// A scale database (TOML, DESIGN §5.2) replacing the shipped one.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// `sim` (the simulated SSD, default), `onnx:MODEL.onnx` (a real model on the renders) or
    /// `recorded` (each `--from` session's detections.jsonl, e.g. an on-device detector's).
    #[arg(long, default_value = "sim", value_parser = parse_detector)]
    pub detector: DetectorArg,
    /// Parameters of the simulated detector (TOML; default: the shipped calibration).
    #[arg(long, value_name = "FILE")]
    pub sim_params: Option<PathBuf>,
    /// Drop detections whose final score p is below this before scoring (default 0: keep all,
    /// as COCO AP expects). With a threshold, recall can change between rows, as in the
    /// paper's Table 2, where the app kept only boxes that survived its modules.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    pub min_score: f64,
}

/// `--detector` as parsed.
#[derive(Debug, Clone)]
pub enum DetectorArg {
    /// The simulated detector.
    Sim,
    /// An ONNX model path.
    Onnx(PathBuf),
    /// The sessions' `detections.jsonl`.
    Recorded,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parsed = s
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if w >= 16 && h >= 16 => Ok((w, h)),
        _ => Err(format!(
            "expected WIDTHxHEIGHT with both sides ≥ 16, e.g. 640x480, got {s:?}"
        )),
    }
}

fn parse_detector(s: &str) -> Result<DetectorArg, String> {
    match s.split_once(':') {
        None if s == "sim" => Ok(DetectorArg::Sim),
        None if s == "recorded" => Ok(DetectorArg::Recorded),
        Some(("onnx", path)) if !path.is_empty() => Ok(DetectorArg::Onnx(PathBuf::from(path))),
        _ => Err(format!(
            "expected `sim`, `onnx:MODEL.onnx` or `recorded`, got {s:?}"
        )),
    }
}

impl DataArgs {
    /// The detector and scale database these options name.
    pub fn setup(&self) -> Result<AblationSetup> {
        let scale_db = match &self.scale_db {
            Some(path) => ScaleDb::from_toml_file(path)?,
            None => ScaleDb::shipped(),
        };
        let detector = match &self.detector {
            DetectorArg::Sim => DetectorChoice::Sim(Box::new(match &self.sim_params {
                Some(path) => SimDetectorParams::load(path)?,
                None => SimDetectorParams::default(),
            })),
            DetectorArg::Onnx(path) => {
                if self.sim_params.is_some() {
                    bail!("--sim-params only applies to --detector sim");
                }
                DetectorChoice::Onnx(path.clone())
            }
            DetectorArg::Recorded => {
                let Some(dir) = &self.from else {
                    bail!("--detector recorded replays the detections.jsonl of --from sessions");
                };
                let recorded = session_dirs(dir)?
                    .iter()
                    .map(|d| {
                        RecordedDetections::read(d)
                            .with_context(|| format!("session {}", d.display()))
                    })
                    .collect::<Result<_>>()?;
                DetectorChoice::Recorded(recorded)
            }
        };
        if !(0.0..=1.0).contains(&self.min_score) {
            bail!("--min-score must lie in [0, 1], got {}", self.min_score);
        }
        Ok(AblationSetup {
            detector,
            scale_db,
            rows: Modules::ablation_rows().to_vec(),
            min_score: self.min_score,
        })
    }

    /// The synthetic configuration these options imply (images only for a real model).
    pub fn synth_config(&self) -> SynthConfig {
        let mut config = SynthConfig::default();
        config.render.images = matches!(self.detector, DetectorArg::Onnx(_));
        if let Some(n) = self.frames {
            config.trajectory.frames = [n, n];
        }
        if let Some((width, height)) = self.size {
            config.render.width = width;
            config.render.height = height;
        }
        config
    }

    /// Loads or generates the sessions.
    pub fn sessions(&self, config: &SynthConfig) -> Result<Vec<Session>> {
        match &self.from {
            Some(dir) => load_sessions(dir, config.render.images),
            None => {
                if self.sessions == 0 {
                    bail!("--sessions must be at least 1");
                }
                Ok(generate_dataset(self.sessions, self.seed, config)?)
            }
        }
    }
}

/// A session folder, or a folder whose sub-folders (sorted by name) are sessions.
pub fn session_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    if dir.join("session.json").exists() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("session.json").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        bail!(
            "{}: no session.json in it or in any sub-folder",
            dir.display()
        );
    }
    Ok(dirs)
}

/// Reads the sessions of [`session_dirs`].
pub fn load_sessions(dir: &Path, images: bool) -> Result<Vec<Session>> {
    session_dirs(dir)?
        .iter()
        .map(|d| {
            Session::read(d, images).with_context(|| format!("reading session {}", d.display()))
        })
        .collect()
}

/// Runs the ablation and prints the tables.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let setup = args.data.setup()?;
    let config = args.data.synth_config();
    eprintln!(
        "ardet ablation: {} ({} rows)",
        match &args.data.from {
            Some(dir) => format!("sessions from {}", dir.display()),
            None => format!(
                "{} synthetic rooms, seed {}",
                args.data.sessions, args.data.seed
            ),
        },
        setup.rows.len()
    );
    let sessions = args.data.sessions(&config)?;
    let n_frames: usize = sessions.iter().map(|s| s.frames.len()).sum();
    let generated = started.elapsed();
    let rows = run_rows(&setup, &sessions, true)?;
    let results_dir = args.out.join("results");
    let report_rows = score_rows(&sessions, &rows, Some(&results_dir))?;
    // The histograms show ALL, where both factors are live.
    let report = Report::new(report_rows)?.with_histogram_row("ALL");
    let files = report.write(&args.out)?;
    println!("{}", report.tables());
    eprintln!(
        "{} sessions, {n_frames} frames; data {:.1} s, total {:.1} s",
        sessions.len(),
        generated.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
    eprintln!(
        "wrote {}, {}, {}, {}, {} and COCO results per row in {}",
        files.results_json.display(),
        files.ap_plot.display(),
        files.pr_plot.display(),
        files.p_scale_hist.display(),
        files.p_map_hist.display(),
        results_dir.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detector_argument_parses_sim_and_onnx() {
        assert!(matches!(parse_detector("sim"), Ok(DetectorArg::Sim)));
        assert!(
            matches!(parse_detector("onnx:m.onnx"), Ok(DetectorArg::Onnx(p)) if p == Path::new("m.onnx"))
        );
        assert!(matches!(
            parse_detector("recorded"),
            Ok(DetectorArg::Recorded)
        ));
        assert!(parse_detector("onnx:").is_err());
        assert!(parse_detector("yolo").is_err());
    }

    #[test]
    fn size_argument_parses_and_rejects_tiny_or_malformed() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("8x8").is_err());
        assert!(parse_size("640*480").is_err());
        assert!(parse_size("x480").is_err());
    }
}
