//! What one ablation run is: the detector, the scale database, the configurations (rows) and
//! the settings every row shares.

use ardet::paper::Modules;
use ardet_scale::{ScaleDb, ScaleFilterConfig, SizeEstimator};
use ardet_session::RecordedDetections;
use ardet_synth::sim_detector::SimDetectorParams;

/// The detector the ablation runs.
#[derive(Debug, Clone)]
pub enum DetectorChoice {
    /// The simulated SSD of `ardet-synth` (needs per-frame ground truth).
    Sim(Box<SimDetectorParams>),
    /// A real ONNX model run on the session's images.
    Onnx(std::path::PathBuf),
    /// A detector's output recorded in each session's `detections.jsonl`, one per session.
    Recorded(Vec<RecordedDetections>),
}

/// Everything one ablation run needs besides the sessions.
#[derive(Debug, Clone)]
pub struct AblationSetup {
    /// The detector.
    pub detector: DetectorChoice,
    /// The scale database (shipped default or `--scale-db`).
    pub scale_db: ScaleDb,
    /// The configurations to run, in report order.
    pub rows: Vec<Modules>,
    /// Final scores `p` below this are dropped before scoring (0 keeps everything, which is
    /// what COCO AP expects; the paper's app kept only boxes that survived its modules, which
    /// is why its AR changes between rows while ours, at 0, cannot).
    pub min_score: f64,
    /// Scale filter settings of every row (the geometry source, `min_points`, …);
    /// `apply_penalty` follows each row's modules and `size_estimator` each row's estimator.
    pub scale_filter: ScaleFilterConfig,
    /// The size estimators (default: the paper's Eq. 1 alone). Rows with the scale filter run
    /// once per estimator; with more than one, their names gain ` [estimator]`. (The map
    /// reads `loc`, not the size, so rows without SF do not depend on the estimator.)
    pub estimators: Vec<SizeEstimator>,
    /// Also run the object stage after `ALL` and evaluate it (spec §7.6): `ardet ablation`
    /// does; sweeps do not.
    pub objects: bool,
}

impl AblationSetup {
    /// A setup with no rows, every detection kept, and the paper's scale filter settings.
    pub fn new(detector: DetectorChoice, scale_db: ScaleDb) -> Self {
        AblationSetup {
            detector,
            scale_db,
            rows: Vec::new(),
            min_score: 0.0,
            scale_filter: ScaleFilterConfig::default(),
            estimators: vec![SizeEstimator::Paper],
            objects: false,
        }
    }

    /// The rows as run: each configuration of `rows`, those with the scale filter once per
    /// estimator, in report order.
    pub fn row_specs(&self) -> Vec<RowSpec> {
        let estimators = if self.estimators.is_empty() {
            &[SizeEstimator::Paper][..]
        } else {
            &self.estimators
        };
        let mut specs = Vec::new();
        for &modules in &self.rows {
            if modules.scale_filter {
                for &estimator in estimators {
                    let name = if estimators.len() > 1 {
                        format!("{} [{estimator}]", modules.row_name())
                    } else {
                        modules.row_name()
                    };
                    specs.push(RowSpec {
                        modules,
                        estimator,
                        name,
                    });
                }
            } else {
                specs.push(RowSpec {
                    modules,
                    estimator: estimators[0],
                    name: modules.row_name(),
                });
            }
        }
        specs
    }
}

/// One row of the report: a configuration of the paper's modules and the size estimator
/// its scale filter uses.
#[derive(Debug, Clone, PartialEq)]
pub struct RowSpec {
    /// The modules.
    pub modules: Modules,
    /// The size estimator (irrelevant to rows that measure no geometry).
    pub estimator: SizeEstimator,
    /// The row's name in the tables and file names.
    pub name: String,
}
