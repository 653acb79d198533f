//! `ardet sweep`: the ablation rerun while one sensor parameter varies — the paper's open
//! question of how the quality of the VIO output affects the method (§5, future work).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use ardet_eval::report::{Series, write_line_plot};
use ardet_synth::generate::SynthConfig;
use ardet_synth::sim_detector::SimDetectorParams;
use serde_json::json;

use super::ablation::DataArgs;
use crate::ablation::{DetectorChoice, run_rows, score_rows};
use crate::output::StagedDir;

/// The parameters `ardet sweep` can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Param {
    /// Point depth noise, as a fraction of depth (VIO model; default 0.01).
    DepthNoise,
    /// Sparse points per frame (VIO model; default 100–500, the value sets both ends).
    PointsPerFrame,
    /// Translation drift of the pose, m/√s (VIO model; default 0.005).
    PoseDrift,
    /// Gravity noise, degrees (VIO model; default 0.3).
    GravityNoise,
    /// How strongly roll hurts the simulated detector: 0 = rotation invariant, 1 = the shipped
    /// calibration; it scales every roll effect (misses, confusion, false positives, jitter,
    /// score penalty).
    RollSensitivity,
}

impl Param {
    fn label(self) -> &'static str {
        match self {
            Param::DepthNoise => "depth noise (fraction of depth)",
            Param::PointsPerFrame => "points per frame",
            Param::PoseDrift => "pose drift (m per sqrt s)",
            Param::GravityNoise => "gravity noise (deg)",
            Param::RollSensitivity => "detector roll sensitivity",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Param::DepthNoise => "depth-noise",
            Param::PointsPerFrame => "points-per-frame",
            Param::PoseDrift => "pose-drift",
            Param::GravityNoise => "gravity-noise",
            Param::RollSensitivity => "roll-sensitivity",
        }
    }

    /// Applies `value` to the synthetic configuration or the detector.
    fn apply(
        self,
        value: f64,
        config: &mut SynthConfig,
        detector: &mut DetectorChoice,
    ) -> Result<()> {
        if !value.is_finite() || value < 0.0 {
            bail!("--values: {value} is not a finite value ≥ 0");
        }
        match self {
            Param::DepthNoise => config.vio.depth_noise_fraction = value,
            Param::PointsPerFrame => {
                if value.fract() != 0.0 || value < 1.0 {
                    bail!("--values: points per frame must be a whole number ≥ 1, got {value}");
                }
                config.vio.points_per_frame = [value as usize, value as usize];
            }
            Param::PoseDrift => config.vio.translation_drift_m_per_sqrt_s = value,
            Param::GravityNoise => config.vio.gravity_noise_deg = value,
            Param::RollSensitivity => {
                let DetectorChoice::Sim(params) = detector else {
                    bail!("roll-sensitivity varies the simulated detector: use --detector sim");
                };
                scale_roll_effects(params, value);
            }
        }
        Ok(())
    }
}

/// Scales every roll effect of the simulated detector by `s` (1 leaves it as calibrated).
fn scale_roll_effects(params: &mut SimDetectorParams, s: f64) {
    let roll = &mut params.roll;
    roll.recall_factor = (1.0 - s * (1.0 - roll.recall_factor)).clamp(0.0, 1.0);
    roll.confusion_prob = (s * roll.confusion_prob).clamp(0.0, 1.0);
    roll.fp_gain *= s;
    roll.jitter_gain *= s;
    roll.logit_penalty *= s;
}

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
}

/// Runs the sweep, prints AP per configuration and value, writes the JSON and the plot.
pub fn run(args: &Args) -> Result<()> {
    if args.data.from.is_some() && args.param != Param::RollSensitivity {
        bail!(
            "--from: recorded sessions cannot be regenerated with another {}",
            args.param.name()
        );
    }
    let base = args.data.setup()?;
    let staged = StagedDir::new(&args.out, args.force, &args.data.input_paths())?;
    let mut by_row: Vec<Series> = base
        .row_specs()
        .into_iter()
        .map(|r| Series {
            name: r.name,
            points: Vec::with_capacity(args.values.len()),
        })
        .collect();
    let mut records = Vec::new();
    for (i, &value) in args.values.iter().enumerate() {
        let mut setup = base.clone();
        let mut config = args.data.synth_config();
        args.param.apply(value, &mut config, &mut setup.detector)?;
        eprintln!(
            "[{}/{}] {} = {value}",
            i + 1,
            args.values.len(),
            args.param.name()
        );
        let sessions = args.data.sessions(&config)?;
        let rows = run_rows(&setup, &sessions, true)?;
        let scored = score_rows(&sessions, &rows, None)?;
        for (series, row) in by_row.iter_mut().zip(&scored) {
            series.points.push((value, 100.0 * row.summary.ap.max(0.0)));
            records
                .push(json!({"value": value, "row": row.name, "summary": row.summary.to_array()}));
        }
    }
    let json_path = staged.path().join("sweep.json");
    let doc = json!({
        "param": args.param.name(),
        "values": args.values,
        "summary_keys": ardet_eval::CocoSummary::KEYS,
        "results": records,
    });
    std::fs::write(&json_path, doc.to_string() + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    let plot_path = staged
        .path()
        .join(format!("sweep_{}.png", args.param.name()));
    write_line_plot(
        &plot_path,
        &format!("AP vs {}", args.param.name()),
        args.param.label(),
        "AP (%)",
        &by_row,
    )?;
    let (json_path, plot_path) = (staged.final_name(&json_path), staged.final_name(&plot_path));
    staged.commit("sweep")?;
    print!("{}", table(args.param, &args.values, &by_row));
    eprintln!("wrote {} and {}", json_path.display(), plot_path.display());
    Ok(())
}

fn table(param: Param, values: &[f64], by_row: &[Series]) -> String {
    let mut s = format!(
        "AP (%) per configuration vs {}\n{:<12}",
        param.name(),
        "row"
    );
    for v in values {
        let _ = write!(s, " {:>9}", format!("{v}"));
    }
    s.push('\n');
    for series in by_row {
        let _ = write!(s, "{:<12}", series.name);
        for (_, ap) in &series.points {
            let _ = write!(s, " {ap:>9.1}");
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_sensitivity_zero_makes_the_detector_rotation_invariant() {
        let mut p = SimDetectorParams::default();
        scale_roll_effects(&mut p, 0.0);
        assert_eq!(p.roll.recall_factor, 1.0);
        assert_eq!(
            (
                p.roll.confusion_prob,
                p.roll.fp_gain,
                p.roll.jitter_gain,
                p.roll.logit_penalty
            ),
            (0.0, 0.0, 0.0, 0.0)
        );
        let mut q = SimDetectorParams::default();
        scale_roll_effects(&mut q, 1.0);
        assert_eq!(q, SimDetectorParams::default());
    }

    #[test]
    fn bad_values_are_rejected_with_the_parameter() {
        let mut c = SynthConfig::default();
        let mut d = DetectorChoice::Sim(Box::default());
        assert!(Param::PointsPerFrame.apply(2.5, &mut c, &mut d).is_err());
        assert!(Param::DepthNoise.apply(f64::NAN, &mut c, &mut d).is_err());
        Param::PointsPerFrame.apply(200.0, &mut c, &mut d).unwrap();
        assert_eq!(c.vio.points_per_frame, [200, 200]);
        let mut onnx = DetectorChoice::Onnx("m.onnx".into());
        assert!(
            Param::RollSensitivity
                .apply(0.5, &mut c, &mut onnx)
                .is_err()
        );
    }
}
