//! Where an experiment's sessions and detector come from: generated synthetic rooms or
//! recorded session folders, the simulated detector, an ONNX model or recorded detections.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet::paper::Modules;
use ardet_scale::{GeometrySource, ScaleDb, ScaleFilterConfig, SizeEstimator};
use ardet_session::{RecordedDetections, Session};
use ardet_synth::generate::SynthConfig;
use ardet_synth::sim_detector::SimDetectorParams;

use crate::setup::{AblationSetup, DetectorChoice};

/// The seed of the default data set (the reporting seed; the simulated detector is calibrated
/// on other seeds).
pub const DEFAULT_SEED: u64 = 0;

/// Which detector an experiment runs, before anything is loaded.
#[derive(Debug, Clone, PartialEq)]
pub enum DetectorSpec {
    /// The simulated detector of `ardet-synth`.
    Sim,
    /// An ONNX model path.
    Onnx(PathBuf),
    /// The sessions' `detections.jsonl`.
    Recorded,
}

impl std::str::FromStr for DetectorSpec {
    type Err = String;

    /// `sim`, `onnx:MODEL.onnx` or `recorded`.
    ///
    /// ```
    /// use ardet_experiment::DetectorSpec;
    /// assert_eq!("sim".parse(), Ok(DetectorSpec::Sim));
    /// assert_eq!("onnx:m.onnx".parse(), Ok(DetectorSpec::Onnx("m.onnx".into())));
    /// assert_eq!("recorded".parse(), Ok(DetectorSpec::Recorded));
    /// assert!("onnx:".parse::<DetectorSpec>().is_err() && "yolo".parse::<DetectorSpec>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            None if s == "sim" => Ok(DetectorSpec::Sim),
            None if s == "recorded" => Ok(DetectorSpec::Recorded),
            Some(("onnx", path)) if !path.is_empty() => Ok(DetectorSpec::Onnx(PathBuf::from(path))),
            _ => Err(format!(
                "expected `sim`, `onnx:MODEL.onnx` or `recorded`, got {s:?}"
            )),
        }
    }
}

/// Everything that decides an experiment's data and detector (the options `ardet ablation`
/// and `ardet sweep` share).
#[derive(Debug, Clone, PartialEq)]
pub struct DataSpec {
    /// Number of synthetic rooms (one session each), generated in memory.
    pub sessions: usize,
    /// Seed of the synthetic data set.
    pub seed: u64,
    /// Frames per synthetic session (`None`: 60–120, drawn per room).
    pub frames: Option<usize>,
    /// Image size of the synthetic sessions (`None`: 640x480).
    pub size: Option<(u32, u32)>,
    /// Recorded sessions instead: a session folder or a folder of them.
    pub from: Option<PathBuf>,
    /// Typed rooms from a textured asset library instead of the shipped furniture.
    pub assets: Option<PathBuf>,
    /// A scale database (TOML) replacing the shipped one.
    pub scale_db: Option<PathBuf>,
    /// The detector.
    pub detector: DetectorSpec,
    /// Parameters of the simulated detector (TOML; `None`: the shipped calibration).
    pub sim_params: Option<PathBuf>,
    /// Final scores below this are dropped before scoring.
    pub min_score: f64,
    /// Where the scale filter takes an object's location from.
    pub geometry: GeometrySource,
    /// The size estimators, in report order.
    pub size_estimators: Vec<SizeEstimator>,
}

impl Default for DataSpec {
    /// The main job's data: 12 synthetic rooms of seed 0, the simulated detector, the
    /// paper's settings.
    fn default() -> Self {
        DataSpec {
            sessions: 12,
            seed: DEFAULT_SEED,
            frames: None,
            size: None,
            from: None,
            assets: None,
            scale_db: None,
            detector: DetectorSpec::Sim,
            sim_params: None,
            min_score: 0.0,
            geometry: GeometrySource::Points,
            size_estimators: vec![SizeEstimator::Paper],
        }
    }
}

impl DataSpec {
    /// Every input path: an output folder may be none of them, nor a folder above one.
    pub fn input_paths(&self) -> Vec<&Path> {
        let mut paths: Vec<&Path> = [&self.from, &self.assets, &self.scale_db, &self.sim_params]
            .into_iter()
            .flatten()
            .map(PathBuf::as_path)
            .collect();
        if let DetectorSpec::Onnx(model) = &self.detector {
            paths.push(model);
        }
        paths
    }

    /// The detector and scale database these options name, with the paper's seven rows.
    pub fn setup(&self) -> Result<AblationSetup> {
        let scale_db = match &self.scale_db {
            Some(path) => ScaleDb::from_toml_file(path)?,
            None => ScaleDb::shipped(),
        };
        let detector = match &self.detector {
            DetectorSpec::Sim => DetectorChoice::Sim(Box::new(match &self.sim_params {
                Some(path) => SimDetectorParams::load(path)?,
                None => SimDetectorParams::default(),
            })),
            DetectorSpec::Onnx(path) => {
                if self.sim_params.is_some() {
                    bail!("--sim-params only applies to --detector sim");
                }
                DetectorChoice::Onnx(path.clone())
            }
            DetectorSpec::Recorded => {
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
            scale_filter: ScaleFilterConfig {
                geometry: self.geometry,
                ..ScaleFilterConfig::default()
            },
            estimators: self.size_estimators.clone(),
            objects: false,
        })
    }

    /// The synthetic configuration these options imply (images only for a real model).
    pub fn synth_config(&self) -> SynthConfig {
        let mut config = SynthConfig::default();
        if let Some(dir) = &self.assets {
            config.furniture = ardet_synth::generate::FurnitureSource::Assets(dir.clone());
        }
        config.render.images = matches!(self.detector, DetectorSpec::Onnx(_));
        if let Some(n) = self.frames {
            config.trajectory.frames = [n, n];
        }
        if let Some((width, height)) = self.size {
            config.render.width = width;
            config.render.height = height;
        }
        if self.geometry == GeometrySource::Depth {
            config.depth = Some(ardet_synth::depth::DepthConfig::quarter_of(
                config.render.width,
                config.render.height,
            ));
        }
        config
    }

    /// How many sessions there are: `sessions`, or the session folders of `from`.
    pub fn session_count(&self) -> Result<usize> {
        match &self.from {
            Some(dir) => Ok(session_dirs(dir)?.len()),
            None => Ok(self.sessions),
        }
    }

    /// Loads or generates the sessions.
    pub fn sessions(&self, config: &SynthConfig) -> Result<Vec<Session>> {
        self.sessions_in(config, 0..self.session_count()?)
    }

    /// Loads or generates the sessions with indices in `range` (a shard): room `i` of the
    /// synthetic set is the same session whichever range it is generated in.
    pub fn sessions_in(
        &self,
        config: &SynthConfig,
        range: std::ops::Range<usize>,
    ) -> Result<Vec<Session>> {
        match &self.from {
            Some(dir) => session_dirs(dir)?[range]
                .iter()
                .map(|d| {
                    Session::read(d, config.render.images)
                        .with_context(|| format!("reading session {}", d.display()))
                })
                .collect(),
            None => {
                if self.sessions == 0 {
                    bail!("--sessions must be at least 1");
                }
                Ok(ardet_synth::generate::generate_sessions(
                    range, self.seed, config,
                )?)
            }
        }
    }

    /// The session names listings show: folder names with `from`, else `room_NN`.
    pub fn session_names(&self, n: usize) -> Result<Vec<String>> {
        match &self.from {
            Some(dir) => Ok(session_dirs(dir)?
                .iter()
                .map(|d| {
                    d.file_name()
                        .map_or_else(|| d.display().to_string(), |n| n.to_string_lossy().into())
                })
                .collect()),
            None => Ok((0..n).map(|i| format!("room_{i:02}")).collect()),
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
