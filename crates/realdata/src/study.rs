//! The metric-size study behind `ardet study sizes`: how well the scale filter's measurement
//! — an object's metric size from the box and the geometry inside it (the paper's Eq. 1) —
//! holds on real frames, per size estimator and geometry source.
//!
//! For every annotated object of every frame (COCO-mapped or not; `annotations.json`), the
//! study runs the real [`PaperScaleFilter`] on the object's ground-truth box in the upright
//! view (`box_upright`, the view the orientation stage gives, as in the pipeline), with
//!
//! - each [`SizeEstimator`] (`paper`, `depth`, `gravity`), and
//! - each geometry: `all_points` (every point of the session), `N` (N points sampled
//!   uniformly without replacement from the frame's points, `trials` times with different
//!   seeds — the density of a VIO's sparse cloud; all points when the frame has fewer), and
//!   `depth_map` (the frame's depth image, [`GeometrySource::Depth`]),
//!
//! and compares the estimate `(D_w, D_h)` with the truth: `true_width_m` (the box's apparent
//! width across the view) and `true_height_m`. Statistics ([`Stats`]) pool every trial of
//! every object of a data set: median and interquartile range of the ratios estimated/true
//! (numpy's default linear interpolation between order statistics), the fraction of trials
//! with fewer than `min_points` points (or depth pixels) in the box, and — the question
//! whether the shipped scale database is right about real objects — the fraction of
//! COCO-mapped object observations (object × frame) whose true `[width, height]` lies
//! inside the database range of its category. `untruncated` restricts to objects whose
//! projected 3D box lies less than 10 % outside the image.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ardet_core::nalgebra::Point3;
use ardet_core::{BBox, Category, Detection, Orientation, ScaleContext, ScaleFilter};
use ardet_orient::{GravityOrientation, OrientConfig};
use ardet_scale::{GeometrySource, PaperScaleFilter, ScaleDb, ScaleFilterConfig, SizeEstimator};
use ardet_session::Session;
use ardet_synth::rng::{SynthRng, mix64};
use serde::Serialize;

use crate::annotations::{self, AnnotatedObject, Annotations};
use crate::error::{Result, format_err};

/// What the study measures with.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// Sampled point counts (default 100, 300, 1000).
    pub samples: Vec<usize>,
    /// Seeds per sampled count (default 50).
    pub trials: usize,
    /// Base seed of the sampling.
    pub seed: u64,
    /// The scale filter's `min_points` (default 3).
    pub min_points: usize,
}

impl Default for StudyConfig {
    fn default() -> Self {
        StudyConfig {
            samples: vec![100, 300, 1000],
            trials: 50,
            seed: 0,
            min_points: 3,
        }
    }
}

/// One geometry condition of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum StudyGeometry {
    /// Every point of the frame.
    AllPoints,
    /// This many points sampled from the frame's.
    Sampled(usize),
    /// The frame's depth image.
    DepthMap,
}

impl StudyGeometry {
    /// `all_points`, `100`, …, `depth_map` (the JSON keys).
    pub fn name(&self) -> String {
        match self {
            StudyGeometry::AllPoints => "all_points".into(),
            StudyGeometry::Sampled(n) => n.to_string(),
            StudyGeometry::DepthMap => "depth_map".into(),
        }
    }
}

/// A session with its annotations.
#[derive(Debug, Clone)]
pub struct StudySession {
    /// The folder name.
    pub name: String,
    /// The session (with points and depth maps; images are not needed).
    pub session: Session,
    /// Its `annotations.json`.
    pub annotations: Annotations,
}

/// Imports the realdata folder `realdata` (both data sets, default options) into a temporary
/// folder, reads the sessions back and removes the folder.
pub fn import_and_load(realdata: &Path) -> Result<Vec<StudySession>> {
    let tmp = std::env::temp_dir().join(format!("ardet-study-{}", std::process::id()));
    let imported = crate::import(
        realdata,
        crate::Dataset::All,
        crate::ImportOptions::default(),
        &tmp,
    )
    .and_then(|_| load_sessions(&tmp));
    let _ = std::fs::remove_dir_all(&tmp);
    imported
}

/// Reads `dir` as one imported session (it holds `session.json`) or as a folder of them
/// (every subfolder with a `session.json`, by name). Each needs an `annotations.json`.
pub fn load_sessions(dir: &Path) -> Result<Vec<StudySession>> {
    let mut dirs: Vec<PathBuf> = Vec::new();
    if dir.join("session.json").is_file() {
        dirs.push(dir.to_path_buf());
    } else {
        let entries = std::fs::read_dir(dir).map_err(crate::error::io_err(dir))?;
        for entry in entries {
            let path = entry.map_err(crate::error::io_err(dir))?.path();
            if path.join("session.json").is_file() {
                dirs.push(path);
            }
        }
        dirs.sort();
    }
    if dirs.is_empty() {
        return Err(format_err(
            dir,
            "",
            "no session folder (with session.json) here; import one with `ardet import realdata ../shared/realdata --out DIR`",
        ));
    }
    dirs.iter()
        .map(|d| {
            let session = Session::read(d, false)?;
            let annotations = Annotations::read(d)?;
            if annotations.frames.len() != session.frames.len() {
                return Err(format_err(
                    d.join(annotations::FILE_NAME),
                    "frames",
                    format!(
                        "{} frames, but the session has {}",
                        annotations.frames.len(),
                        session.frames.len()
                    ),
                ));
            }
            Ok(StudySession {
                name: d
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                session,
                annotations,
            })
        })
        .collect()
}

/// One estimate of one object in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// `sunrgbd` or `scannet`.
    pub dataset: String,
    /// Session folder name.
    pub session: String,
    /// Frame index.
    pub frame: u64,
    /// The annotated object.
    pub object: AnnotatedObject,
    /// The estimator.
    pub estimator: SizeEstimator,
    /// The geometry condition.
    pub geometry: StudyGeometry,
    /// Trial (seed index) for sampled geometry, else 0.
    pub trial: usize,
    /// `[D_w, D_h]`, `None` with fewer than `min_points` points in the box.
    pub estimate: Option<[f64; 2]>,
}

impl Measurement {
    /// `[D_w / true width, D_h / true height]`.
    pub fn ratios(&self) -> Option<[f64; 2]> {
        self.estimate
            .map(|[w, h]| [w / self.object.true_width_m, h / self.object.true_height_m])
    }
}

/// Statistics of one (data set, estimator, geometry, subset) cell; ratios are estimated/true.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Trials with a measurement.
    pub n: usize,
    /// Median height ratio (`null` when `n = 0`).
    pub height_median: Option<f64>,
    /// `[q1, q3]` of the height ratio.
    pub height_iqr: Option<[f64; 2]>,
    /// Median width ratio.
    pub width_median: Option<f64>,
    /// `[q1, q3]` of the width ratio.
    pub width_iqr: Option<[f64; 2]>,
    /// Fraction of trials with fewer than `min_points` in the box.
    pub few_points_fraction: Option<f64>,
    /// Fraction of COCO-mapped observations whose true size is inside the database range
    /// (`null` without any).
    pub in_db_fraction: Option<f64>,
}

/// `all` and `untruncated` statistics of one cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Subsets {
    /// Every object.
    pub all: Stats,
    /// Objects whose projected 3D box lies less than 10 % outside the image.
    pub untruncated: Stats,
}

/// The study's result.
#[derive(Debug, Clone)]
pub struct Study {
    /// Every measurement, in a fixed order (session, frame, estimator, geometry, trial,
    /// object).
    pub measurements: Vec<Measurement>,
    /// `dataset → estimator → geometry → subsets`.
    pub stats: BTreeMap<String, BTreeMap<String, BTreeMap<String, Subsets>>>,
    /// The geometry conditions, in report order.
    pub geometries: Vec<StudyGeometry>,
}

/// Runs the study over `sessions` (see the module docs).
pub fn run(sessions: &[StudySession], config: &StudyConfig, db: &ScaleDb) -> Result<Study> {
    if config.trials == 0 {
        return Err(crate::error::format_err(
            std::path::Path::new("study"),
            "trials",
            "must be at least 1",
        ));
    }
    if let Some(&n) = config.samples.iter().find(|&&n| n == 0) {
        return Err(crate::error::format_err(
            std::path::Path::new("study"),
            "points",
            format!("{n} is not a point count (give counts ≥ 1)"),
        ));
    }
    let mut geometries = vec![StudyGeometry::AllPoints];
    geometries.extend(config.samples.iter().map(|&n| StudyGeometry::Sampled(n)));
    let has_depth = sessions
        .iter()
        .any(|s| s.session.frames.iter().any(|f| f.depth.is_some()));
    if has_depth {
        geometries.push(StudyGeometry::DepthMap);
    }
    let mut measurements = Vec::new();
    let mut orientation = GravityOrientation::new(OrientConfig::default());
    // One filter per estimator and source, reused (its buffers only grow).
    let mut filters = Vec::new();
    for estimator in SizeEstimator::ALL {
        for geometry in GeometrySource::ALL {
            let config = ScaleFilterConfig {
                size_estimator: estimator,
                geometry,
                min_points: config.min_points,
                apply_penalty: false,
                ..ScaleFilterConfig::default()
            };
            let filter = PaperScaleFilter::new(db.clone(), config)
                .map_err(|e| format_err("", "scale filter", e.to_string()))?;
            filters.push(filter);
        }
    }
    // `filters` is laid out estimator-major, in the order of the `ALL` arrays.
    let filter_index = |estimator: SizeEstimator, geometry: StudyGeometry| {
        let source = if geometry == StudyGeometry::DepthMap {
            GeometrySource::Depth
        } else {
            GeometrySource::Points
        };
        let e = SizeEstimator::ALL.iter().position(|&x| x == estimator)?;
        let g = GeometrySource::ALL.iter().position(|&x| x == source)?;
        Some(e * GeometrySource::ALL.len() + g)
    };
    for (s_index, s) in sessions.iter().enumerate() {
        let dataset = s
            .session
            .dataset
            .clone()
            .unwrap_or_else(|| s.annotations.dataset.clone());
        for (frame, annotated) in s.session.frames.iter().zip(&s.annotations.frames) {
            let ar = frame.ar_frame(&s.session.intrinsics)?;
            let upright = orientation.upright(&ar)?;
            let detections = annotated
                .objects
                .iter()
                .map(|o| detection(o, &s.name, frame.index))
                .collect::<Result<Vec<_>>>()?;
            for estimator in SizeEstimator::ALL {
                for &geometry in &geometries {
                    let trials = match geometry {
                        StudyGeometry::Sampled(_) => config.trials.max(1),
                        _ => 1,
                    };
                    if geometry == StudyGeometry::DepthMap && frame.depth.is_none() {
                        continue;
                    }
                    for trial in 0..trials {
                        let sampled;
                        let frame_for = match geometry {
                            StudyGeometry::Sampled(n) => {
                                let stream = mix64(
                                    (s_index as u64) << 40 ^ frame.index << 20 ^ (n as u64) << 8,
                                ) ^ trial as u64;
                                sampled = sample(&frame.points_in_world, n, config.seed, stream);
                                ar.with_points(&sampled)
                            }
                            _ => ar,
                        };
                        let Some(i) = filter_index(estimator, geometry) else {
                            continue;
                        };
                        let filter = &mut filters[i];
                        let mut assessed = Vec::new();
                        filter.assess(
                            &ScaleContext::new(&frame_for, &upright),
                            &detections,
                            &mut assessed,
                        )?;
                        let estimates = assessed.into_iter().map(|a| a.geometry.map(|g| g.size_m));
                        for (object, estimate) in annotated.objects.iter().zip(estimates) {
                            measurements.push(Measurement {
                                dataset: dataset.clone(),
                                session: s.name.clone(),
                                frame: frame.index,
                                object: object.clone(),
                                estimator,
                                geometry,
                                trial,
                                estimate,
                            });
                        }
                    }
                }
            }
        }
    }
    let stats = statistics(&measurements, &geometries, db);
    Ok(Study {
        measurements,
        stats,
        geometries,
    })
}

/// The object's upright box as a detection (its label is never consulted: the study does
/// not penalise).
fn detection(o: &AnnotatedObject, session: &str, frame: u64) -> Result<Detection> {
    let [x0, y0, x1, y1] = o.box_upright;
    let bbox = BBox::new(x0, y0, x1, y1).map_err(|e| {
        format_err(
            PathBuf::from(session).join(annotations::FILE_NAME),
            format!("frames[{frame}].objects[id {}].box_upright", o.id),
            e.to_string(),
        )
    })?;
    let label = match &o.coco {
        Some(name) => Category::from_name(name)?,
        None => Category::from_name("person")?,
    };
    Ok(Detection {
        bbox,
        label,
        p_l: 1.0,
    })
}

/// `n` of `points`, uniformly without replacement (a partial Fisher–Yates shuffle), in a
/// deterministic order; all of them when there are no more than `n`.
fn sample(points: &[Point3<f64>], n: usize, seed: u64, stream: u64) -> Vec<Point3<f64>> {
    if points.len() <= n {
        return points.to_vec();
    }
    let mut rng = SynthRng::derive(seed, stream);
    let mut index: Vec<usize> = (0..points.len()).collect();
    for i in 0..n {
        let j = i + rng.below(points.len() - i);
        index.swap(i, j);
    }
    index[..n].iter().map(|&i| points[i]).collect()
}

/// numpy's default (`linear`) quantile of sorted values.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

fn stats(cell: &[&Measurement], db: &ScaleDb) -> Stats {
    let ratios: Vec<[f64; 2]> = cell.iter().filter_map(|m| m.ratios()).collect();
    let sorted = |i: usize| {
        let mut v: Vec<f64> = ratios.iter().map(|r| r[i]).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let (w, h) = (sorted(0), sorted(1));
    let iqr = |v: &[f64]| Some([quantile(v, 0.25)?, quantile(v, 0.75)?]);
    // One vote per observation (object × frame), from the cell's first trial of it.
    let mut seen = std::collections::BTreeSet::new();
    let (mut coco, mut inside) = (0usize, 0usize);
    for m in cell {
        let Some(name) = &m.object.coco else { continue };
        if !seen.insert((m.session.as_str(), m.frame, m.object.id)) {
            continue;
        }
        let Ok(category) = Category::from_name(name) else {
            continue;
        };
        if let Ok(range) = db.range(category) {
            coco += 1;
            inside += usize::from(range.contains([m.object.true_width_m, m.object.true_height_m]));
        }
    }
    Stats {
        n: ratios.len(),
        height_median: quantile(&h, 0.5),
        height_iqr: iqr(&h),
        width_median: quantile(&w, 0.5),
        width_iqr: iqr(&w),
        few_points_fraction: (!cell.is_empty()).then(|| {
            cell.iter().filter(|m| m.estimate.is_none()).count() as f64 / cell.len() as f64
        }),
        in_db_fraction: (coco > 0).then(|| inside as f64 / coco as f64),
    }
}

fn statistics(
    measurements: &[Measurement],
    geometries: &[StudyGeometry],
    db: &ScaleDb,
) -> BTreeMap<String, BTreeMap<String, BTreeMap<String, Subsets>>> {
    let datasets: std::collections::BTreeSet<&str> =
        measurements.iter().map(|m| m.dataset.as_str()).collect();
    let mut out = BTreeMap::new();
    for dataset in datasets {
        let mut by_estimator = BTreeMap::new();
        for estimator in SizeEstimator::ALL {
            let mut by_geometry = BTreeMap::new();
            for geometry in geometries {
                let cell: Vec<&Measurement> = measurements
                    .iter()
                    .filter(|m| {
                        m.dataset == dataset && m.estimator == estimator && m.geometry == *geometry
                    })
                    .collect();
                if cell.is_empty() {
                    continue;
                }
                let untruncated: Vec<&Measurement> = cell
                    .iter()
                    .copied()
                    .filter(|m| m.object.untruncated)
                    .collect();
                by_geometry.insert(
                    geometry.name(),
                    Subsets {
                        all: stats(&cell, db),
                        untruncated: stats(&untruncated, db),
                    },
                );
            }
            by_estimator.insert(estimator.name().to_owned(), by_geometry);
        }
        out.insert(dataset.to_owned(), by_estimator);
    }
    out
}

impl Study {
    /// `{dataset: {estimator: {geometry: {"all": S, "untruncated": S}}}}` (the `--json`
    /// output).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.stats).unwrap_or(serde_json::Value::Null)
    }

    /// The table `ardet study sizes` prints.
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let fmt = |v: Option<f64>| v.map_or("  n/a".to_owned(), |v| format!("{v:5.2}"));
        let iqr = |v: Option<[f64; 2]>| {
            v.map_or("      n/a     ".to_owned(), |[a, b]| {
                format!("[{a:5.2}, {b:5.2}]")
            })
        };
        let pct = |v: Option<f64>| v.map_or(" n/a".to_owned(), |v| format!("{:3.0}%", 100.0 * v));
        let mut t = String::new();
        let _ = writeln!(
            t,
            "Metric size from the box vs the truth (estimated/true: median [IQR]); n = trials measured,\n\
             few = trials with < min_points in the box, in DB = COCO objects whose true size the scale DB accepts"
        );
        for (dataset, by_estimator) in &self.stats {
            for subset in ["all", "untruncated"] {
                let _ = writeln!(t);
                let _ = writeln!(
                    t,
                    "{dataset} ({subset})\nestimator  geometry        n  height                       width                        few  in DB"
                );
                for estimator in SizeEstimator::ALL {
                    let Some(by_geometry) = by_estimator.get(estimator.name()) else {
                        continue;
                    };
                    for geometry in &self.geometries {
                        let Some(cell) = by_geometry.get(&geometry.name()) else {
                            continue;
                        };
                        let s = if subset == "all" {
                            &cell.all
                        } else {
                            &cell.untruncated
                        };
                        let _ = writeln!(
                            t,
                            "{:<10} {:<10} {:>6}  {} {}  {} {}  {} {}",
                            estimator.name(),
                            geometry.name(),
                            s.n,
                            fmt(s.height_median),
                            iqr(s.height_iqr),
                            fmt(s.width_median),
                            iqr(s.width_iqr),
                            pct(s.few_points_fraction),
                            pct(s.in_db_fraction),
                        );
                    }
                }
            }
        }
        t
    }

    /// Writes `study.json` and `sizes_scatter.png` (all points) into `dir`; returns the JSON
    /// text.
    pub fn write(&self, dir: &Path) -> Result<String> {
        let json = serde_json::to_string_pretty(&self.to_json())
            .map_err(|e| crate::error::format_err(dir.join("study.json"), "", e.to_string()))?
            + "\n";
        let path = dir.join("study.json");
        std::fs::write(&path, &json).map_err(crate::error::io_err(&path))?;
        self.write_scatter(&dir.join("sizes_scatter.png"), StudyGeometry::AllPoints)?;
        Ok(json)
    }

    /// The scatter plot of estimated against true height and width (log-log, one colour per
    /// estimator), for one geometry condition, every data set pooled.
    pub fn write_scatter(&self, path: &Path, geometry: StudyGeometry) -> Result<()> {
        use ardet_eval::report::{ScatterPanel, ScatterSeries, write_log_scatter};
        let panel = |title: &str, dim: usize| ScatterPanel {
            title: title.to_owned(),
            series: SizeEstimator::ALL
                .iter()
                .map(|&e| ScatterSeries {
                    name: e.name().to_owned(),
                    points: self
                        .measurements
                        .iter()
                        .filter(|m| m.estimator == e && m.geometry == geometry)
                        .filter_map(|m| {
                            let est = m.estimate?[dim];
                            let truth = if dim == 0 {
                                m.object.true_width_m
                            } else {
                                m.object.true_height_m
                            };
                            (est > 0.0 && truth > 0.0).then_some((truth, est))
                        })
                        .collect(),
                })
                .collect(),
        };
        let title = format!(
            "Estimated vs true object size, real frames ({})",
            geometry.name()
        );
        write_log_scatter(
            path,
            &title,
            "true size (m)",
            "estimated size (m)",
            (0.1, 10.0),
            &[panel("height", 1), panel("width", 0)],
        )
        .map_err(|e| format_err(path, "", e.to_string()))
    }
}
