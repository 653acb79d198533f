//! The sweep behind `ardet sweep`: the ablation rerun while one sensor parameter varies — the paper's open
//! question of how the quality of the VIO output affects the method (§5, future work).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet_eval::report::{Series, write_line_plot};
use ardet_synth::generate::SynthConfig;
use ardet_synth::sim_detector::SimDetectorParams;
use serde_json::json;

use crate::data::DataSpec;
use crate::run::{Partial, RunResults, Shard};
use crate::scoring::score_rows;
use crate::setup::DetectorChoice;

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
    /// Every parameter.
    pub const ALL: [Param; 5] = [
        Param::DepthNoise,
        Param::PointsPerFrame,
        Param::PoseDrift,
        Param::GravityNoise,
        Param::RollSensitivity,
    ];

    /// The parameter named `name` (as [`Param::name`] writes it).
    pub fn from_name(name: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The axis label of the plot.
    pub fn label(self) -> &'static str {
        match self {
            Param::DepthNoise => "depth noise (fraction of depth)",
            Param::PointsPerFrame => "points per frame",
            Param::PoseDrift => "pose drift (m per sqrt s)",
            Param::GravityNoise => "gravity noise (deg)",
            Param::RollSensitivity => "detector roll sensitivity",
        }
    }

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Param::DepthNoise => "depth-noise",
            Param::PointsPerFrame => "points-per-frame",
            Param::PoseDrift => "pose-drift",
            Param::GravityNoise => "gravity-noise",
            Param::RollSensitivity => "roll-sensitivity",
        }
    }

    /// Applies `value` to the synthetic configuration or the detector.
    pub fn apply(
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

/// What `ardet sweep` is asked to do.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The parameter to vary.
    pub param: Param,
    /// Its values, in order.
    pub values: Vec<f64>,
    /// Sessions, detector and settings.
    pub data: DataSpec,
    /// Which shard to run (`Shard::WHOLE`: all sessions, then the report).
    pub shard: Shard,
    /// Show a progress bar.
    pub progress: bool,
}

/// Runs the sweep into `out`: `sweep.json`, the plot and the table of a whole run, or the
/// `partial.json` of a shard. Returns the text for standard output and the files written
/// (relative to `out`).
pub fn run_sweep(options: &SweepOptions, out: &Path) -> Result<(String, Vec<PathBuf>)> {
    let data = &options.data;
    if data.from.is_some() && options.param != Param::RollSensitivity {
        bail!(
            "--from: recorded sessions cannot be regenerated with another {}",
            options.param.name()
        );
    }
    let base = data.setup()?;
    let total = data.session_count()?;
    let range = options.shard.range(total);
    let mut runs = Vec::with_capacity(options.values.len());
    for (i, &value) in options.values.iter().enumerate() {
        let mut setup = base.clone();
        let mut config = data.synth_config();
        options
            .param
            .apply(value, &mut config, &mut setup.detector)?;
        if options.progress {
            eprintln!(
                "[{}/{}] {} = {value}",
                i + 1,
                options.values.len(),
                options.param.name()
            );
        }
        let sessions = data.sessions_in(&config, range.clone())?;
        runs.push((
            value,
            RunResults::run(&setup, &sessions, range.start, options.progress)?,
        ));
    }
    let partial = Partial {
        kind: format!("sweep {}", options.param.name()),
        config: format!(
            "sweep {} values={:?} {}",
            options.param.name(),
            options.values,
            crate::ablation::fingerprint(&crate::AblationOptions {
                data: data.clone(),
                shard: Shard::WHOLE,
                seeds: 1,
                list_detections: false,
                tide: false,
                progress: false,
            })
        ),
        shard: options.shard,
        sessions_total: total,
        runs,
    };
    if options.shard != Shard::WHOLE {
        partial.write(out)?;
        return Ok((
            format!(
                "shard {}: sessions {}..{} of {total}; merge every shard's folder with `ardet merge`\n",
                options.shard, range.start, range.end
            ),
            vec![PathBuf::from(crate::run::PARTIAL_FILE)],
        ));
    }
    write_sweep_report(&partial, out)
}

/// Writes `sweep.json`, `sweep_<param>.png` and returns the table: the same for a whole run
/// and for `ardet merge` of its shards.
pub fn write_sweep_report(partial: &Partial, out: &Path) -> Result<(String, Vec<PathBuf>)> {
    let param = partial
        .kind
        .strip_prefix("sweep ")
        .and_then(Param::from_name)
        .with_context(|| format!("partial results of `{}`, not of a sweep", partial.kind))?;
    let values: Vec<f64> = partial.runs.iter().map(|(v, _)| *v).collect();
    let mut by_row: Vec<Series> = Vec::new();
    let mut records = Vec::new();
    for (value, results) in &partial.runs {
        let scored = score_rows(
            &results.gt_original,
            &results.gt_upright,
            &results.rows,
            None,
        )?;
        if by_row.is_empty() {
            by_row = scored
                .iter()
                .map(|r| Series {
                    name: r.name.clone(),
                    points: Vec::with_capacity(values.len()),
                })
                .collect();
        }
        for (series, row) in by_row.iter_mut().zip(&scored) {
            series
                .points
                .push((*value, 100.0 * row.summary.ap.max(0.0)));
            records
                .push(json!({"value": value, "row": row.name, "summary": row.summary.to_array()}));
        }
    }
    let json_path = out.join("sweep.json");
    let doc = json!({
        "param": param.name(),
        "values": values,
        "summary_keys": ardet_eval::CocoSummary::KEYS,
        "results": records,
    });
    std::fs::write(&json_path, doc.to_string() + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    let plot = format!("sweep_{}.png", param.name());
    write_line_plot(
        &out.join(&plot),
        &format!("AP vs {}", param.name()),
        param.label(),
        "AP (%)",
        &by_row,
    )?;
    Ok((
        table(param, &values, &by_row),
        vec![PathBuf::from("sweep.json"), PathBuf::from(plot)],
    ))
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
