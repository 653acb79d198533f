//! The ablation harness behind `ardet ablation` and `ardet sweep`: runs the paper's module
//! configurations over AR sessions, scores each in its own image frame and builds the report.
//!
//! Per configuration ([`Modules`]) and session, a fresh [`paper_pipeline`] (fresh map) runs
//! every frame in order; rows and sessions run in parallel (rayon) and are gathered in a fixed
//! order, so the output is identical for any thread count. Rows with orientation correction are
//! scored against the upright ground truth, the others against the original (paper §4).

use std::path::Path;

use anyhow::{Context, Result, bail};
use ardet::orient::{GravityOrientation, OrientConfig};
use ardet::paper::{Modules, PaperConfig, Switch, paper_pipeline};
use ardet_core::{DetectContext, Detection, Detector, FrameOutput, Pipeline};
use ardet_eval::report::{FactorSample, Frame, ReportRow};
use ardet_eval::{CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances, evaluate};
use ardet_scale::{ScaleDb, ScaleFilterConfig, SizeEstimator};
use ardet_synth::detections::{RecordedDetections, View};
use ardet_synth::session::{FrameGt, Session};
use ardet_synth::sim_detector::{SimDetector, SimDetectorParams, SimFrameInput};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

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

/// The detections of one configuration over all sessions.
#[derive(Debug, Clone)]
pub struct RowResult {
    /// The configuration.
    pub spec: RowSpec,
    /// COCO results with global image ids.
    pub detections: Vec<CocoDetection>,
    /// `(p_scale, p_map)` per detection, parallel to `detections`.
    pub factors: Vec<(f64, f64)>,
    /// Per detection, parallel to `detections`: the detector's `p_l`, the measured metric
    /// size `(D_w, D_h)` and how many points it rests on (`None` without geometry), and the
    /// detection's position `(session, frame)`.
    pub details: Vec<DetectionDetail>,
}

/// What the per-detection listing shows besides the COCO result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionDetail {
    /// Session index.
    pub session: usize,
    /// Frame index.
    pub frame: u64,
    /// The detector's probability.
    pub p_l: f64,
    /// `(D_w, D_h)` in metres and the number of points (or depth pixels) behind it.
    pub size: Option<([f64; 2], usize)>,
}

/// Global COCO image id of frame `frame` of session `session`.
pub fn image_id(session: usize, frame: u64) -> i64 {
    (session as i64) * 100_000 + frame as i64
}

/// The ground truth of one view of all sessions as one COCO data set (image ids from
/// [`image_id`]).
pub fn coco_ground_truth(sessions: &[Session], frame: Frame) -> Result<CocoInstances> {
    let mut gt = CocoInstances {
        images: Vec::new(),
        annotations: Vec::new(),
        categories: CocoCategory::coco80(),
    };
    let mut next_id = 1;
    for (s, session) in sessions.iter().enumerate() {
        for f in view_gt(session, frame, s)? {
            let id = image_id(s, f.frame_index);
            gt.images.push(CocoImage {
                id,
                width: Some(f.width),
                height: Some(f.height),
                file_name: None,
            });
            for inst in &f.instances {
                gt.annotations.push(CocoAnnotation {
                    id: next_id,
                    image_id: id,
                    category_id: i64::from(inst.category.coco_id()),
                    bbox: inst.bbox.to_xywh(),
                    area: inst.area_px,
                    iscrowd: false,
                });
                next_id += 1;
            }
        }
    }
    Ok(gt)
}

fn view_gt(session: &Session, frame: Frame, index: usize) -> Result<&[FrameGt]> {
    let gt = match frame {
        Frame::Original => session.gt_original.as_deref(),
        Frame::Upright => session.gt_upright.as_deref(),
    };
    let gt =
        gt.with_context(|| format!("session {index} has no {} ground truth", frame.as_str()))?;
    if gt.len() != session.frames.len() {
        bail!(
            "session {index}: {} ground truth has {} frames, the session {}",
            frame.as_str(),
            gt.len(),
            session.frames.len()
        );
    }
    Ok(gt)
}

/// The frame a configuration is scored in.
pub fn scored_frame(modules: &Modules) -> Frame {
    if modules.orientation {
        Frame::Upright
    } else {
        Frame::Original
    }
}

/// Wraps an angle to (−π, π].
fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// The simulated detector bound to one session: it perceives the ground truth of the view the
/// pipeline detects in. In the upright view the content's residual roll is the true roll minus
/// the roll the orientation stage chose from the noisy gravity.
struct SessionSimDetector<'s> {
    detector: SimDetector,
    session: &'s Session,
    gt: &'s [FrameGt],
    upright: bool,
    seed: u64,
}

impl Detector for SessionSimDetector<'_> {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let index = ctx.frame.index as usize;
        let fail = |what: String| ardet_core::Error::stage(ardet_core::StageKind::Detector, what);
        let gt = self
            .gt
            .get(index)
            .ok_or_else(|| fail(format!("no ground truth for frame {index}")))?;
        let frame = self
            .session
            .frames
            .get(index)
            .ok_or_else(|| fail(format!("no frame {index}")))?;
        let true_roll = frame.truth.as_ref().map(|t| t.roll_rad);
        let image_roll_rad = match (self.upright, true_roll) {
            (true, Some(roll)) => wrap_angle(roll - ctx.upright.roll_rad),
            (true, None) => 0.0,
            // A recording without simulator truth: the roll the recorded gravity implies.
            (false, None) => {
                let g = ctx.frame.gravity.in_camera(&ctx.frame.world_from_camera)?;
                g.x.atan2(g.y)
            }
            (false, Some(roll)) => roll,
        };
        let input = SimFrameInput {
            session_seed: self.seed,
            frame_index: ctx.frame.index,
            image_roll_rad,
            width: gt.width,
            height: gt.height,
            instances: &gt.instances,
        };
        // `out` arrives empty (Detector protocol); the simulated detector clears and fills it.
        self.detector.detect(&input, out);
        Ok(())
    }
}

/// The detector's output on every frame of one session, seen through the orientation stage
/// (`upright`) or not. Every configuration with the same orientation flag replays these, so
/// the detector runs twice per session instead of once per row.
fn detect_session(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
    upright: bool,
) -> Result<Vec<Vec<Detection>>> {
    let orientation = Switch {
        stage: GravityOrientation::new(OrientConfig::default()),
        enabled: upright,
    };
    let frame_kind = if upright {
        Frame::Upright
    } else {
        Frame::Original
    };
    match &setup.detector {
        DetectorChoice::Sim(params) => {
            let detector = SessionSimDetector {
                detector: SimDetector::new(params.as_ref().clone())?,
                session,
                gt: view_gt(session, frame_kind, index)?,
                upright,
                seed: session.seed.unwrap_or(index as u64),
            };
            detections_per_frame(orientation, detector, session, index)
        }
        DetectorChoice::Onnx(model) => {
            if let Some(f) = session.frames.iter().find(|f| f.image.is_none()) {
                bail!(
                    "session {index}, frame {}: the ONNX detector needs images (generate with images or record them)",
                    f.index
                );
            }
            let detector = ardet_detect::OnnxDetector::builder()
                .with_intra_threads(1)?
                .commit_from_file(model)
                .with_context(|| format!("loading {}", model.display()))?;
            detections_per_frame(orientation, detector, session, index)
        }
        DetectorChoice::Recorded(recorded) => {
            let view = if upright {
                View::Upright
            } else {
                View::Original
            };
            let recorded = recorded
                .get(index)
                .with_context(|| format!("no recorded detections for session {index}"))?;
            session
                .frames
                .iter()
                .map(|f| {
                    recorded.get(view, f.index).map(<[Detection]>::to_vec).with_context(|| {
                        format!(
                            "session {index}: detections.jsonl has no {} detections for frame {}",
                            view.as_str(),
                            f.index
                        )
                    })
                })
                .collect()
        }
    }
}

/// The configured detector's output on every frame of `session` in both views, as
/// `detections.jsonl` records it (`ardet synth --detections`).
pub fn record_session(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
) -> Result<RecordedDetections> {
    let mut recorded = RecordedDetections::new();
    for (view, upright) in [(View::Original, false), (View::Upright, true)] {
        for (f, detections) in session
            .frames
            .iter()
            .zip(detect_session(setup, session, index, upright)?)
        {
            recorded.insert(view, f.index, detections);
        }
    }
    Ok(recorded)
}

/// Runs `detector` behind `orientation` on every frame of `session` and keeps its detections.
fn detections_per_frame<D: Detector>(
    orientation: Switch<GravityOrientation>,
    detector: D,
    session: &Session,
    index: usize,
) -> Result<Vec<Vec<Detection>>> {
    let mut pipeline = Pipeline::new()
        .with_orientation(orientation)
        .with_detector(detector);
    let mut output = FrameOutput::default();
    session
        .frames
        .iter()
        .map(|f| {
            let frame = f.ar_frame(&session.intrinsics)?;
            pipeline
                .run_into(&frame, &mut output)
                .with_context(|| format!("session {index}, frame {}", f.index))?;
            Ok(output
                .detections
                .iter()
                .map(|d| Detection {
                    bbox: d.bbox,
                    label: d.label,
                    p_l: d.p_l,
                })
                .collect())
        })
        .collect()
}

/// Replays one session's cached detections, frame by frame.
struct Replayed<'a>(&'a [Vec<Detection>]);

impl Detector for Replayed<'_> {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let cached = self.0.get(ctx.frame.index as usize).ok_or_else(|| {
            ardet_core::Error::stage(
                ardet_core::StageKind::Detector,
                format!("no cached detections for frame {}", ctx.frame.index),
            )
        })?;
        out.extend_from_slice(cached);
        Ok(())
    }
}

/// Runs one configuration over one session on cached detections; one output per frame.
fn run_session(
    setup: &AblationSetup,
    spec: &RowSpec,
    session: &Session,
    index: usize,
    detections: &[Vec<Detection>],
) -> Result<Vec<FrameOutput>> {
    let modules = spec.modules;
    let config = PaperConfig {
        modules,
        scale_db: setup.scale_db.clone(),
        scale_filter: ScaleFilterConfig {
            size_estimator: spec.estimator,
            ..setup.scale_filter
        },
        ..PaperConfig::default()
    };
    let mut pipeline = paper_pipeline(Replayed(detections), config)?;
    session
        .frames
        .iter()
        .map(|f| {
            let frame = f.ar_frame(&session.intrinsics)?;
            pipeline
                .run(&frame)
                .with_context(|| format!("{}: session {index}, frame {}", spec.name, f.index))
        })
        .collect()
}

/// Runs every configuration of `setup` over `sessions` (in parallel), with a progress bar.
pub fn run_rows(
    setup: &AblationSetup,
    sessions: &[Session],
    progress: bool,
) -> Result<Vec<RowResult>> {
    let specs = setup.row_specs();
    let jobs: Vec<(usize, usize)> = (0..specs.len())
        .flat_map(|r| (0..sessions.len()).map(move |s| (r, s)))
        .collect();
    // Pass 1: the detector, once per session and view.
    let views: Vec<(usize, bool)> = (0..sessions.len())
        .flat_map(|s| [(s, false), (s, true)])
        .collect();
    let total = (views.len() + jobs.len()) as u64;
    let bar = if progress {
        ProgressBar::new(total)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} session runs ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message("detector");
    let needed = |upright: bool| setup.rows.iter().any(|m| m.orientation == upright);
    let cached: Vec<Vec<Vec<Detection>>> = views
        .par_iter()
        .map(|&(s, upright)| {
            let out = if needed(upright) {
                detect_session(setup, &sessions[s], s, upright)
            } else {
                Ok(Vec::new())
            };
            bar.inc(1);
            out
        })
        .collect::<Result<_>>()?;
    // Pass 2: every configuration on the cached detections.
    bar.set_message("stages");
    let outputs: Vec<Vec<FrameOutput>> = jobs
        .par_iter()
        .map(|&(r, s)| {
            let spec = &specs[r];
            let out = run_session(
                setup,
                spec,
                &sessions[s],
                s,
                &cached[2 * s + usize::from(spec.modules.orientation)],
            );
            bar.inc(1);
            out
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();

    let mut rows: Vec<RowResult> = specs
        .into_iter()
        .map(|spec| RowResult {
            spec,
            detections: Vec::new(),
            factors: Vec::new(),
            details: Vec::new(),
        })
        .collect();
    for (&(r, s), session_outputs) in jobs.iter().zip(outputs) {
        let row = &mut rows[r];
        for (frame, output) in sessions[s].frames.iter().zip(session_outputs) {
            for d in output
                .detections
                .into_iter()
                .filter(|d| d.p >= setup.min_score)
            {
                row.detections.push(CocoDetection {
                    image_id: image_id(s, frame.index),
                    category_id: i64::from(d.label.coco_id()),
                    bbox: d.bbox.to_xywh(),
                    score: d.p,
                });
                row.factors.push((d.p_scale, d.p_map));
                row.details.push(DetectionDetail {
                    session: s,
                    frame: frame.index,
                    p_l: d.p_l,
                    size: d.geometry.map(|g| (g.size_m, g.n_points)),
                });
            }
        }
    }
    Ok(rows)
}

/// Which detections match a ground-truth box of their category at IoU ≥ `iou` — COCO's greedy
/// matching (per image and category, descending score, each GT matched once, crowds never).
pub fn true_positives(gt: &CocoInstances, detections: &[CocoDetection], iou: f64) -> Vec<bool> {
    use std::collections::BTreeMap;
    let mut by_key: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
    for (i, a) in gt.annotations.iter().enumerate() {
        if !a.iscrowd {
            by_key
                .entry((a.image_id, a.category_id))
                .or_default()
                .push(i);
        }
    }
    let mut order: Vec<usize> = (0..detections.len()).collect();
    order.sort_by(|&a, &b| {
        detections[b]
            .score
            .total_cmp(&detections[a].score)
            .then(a.cmp(&b))
    });
    let mut used = vec![false; gt.annotations.len()];
    let mut tp = vec![false; detections.len()];
    for i in order {
        let d = &detections[i];
        let Some(candidates) = by_key.get(&(d.image_id, d.category_id)) else {
            continue;
        };
        let mut best = (iou, None);
        for &g in candidates {
            if used[g] {
                continue;
            }
            let v = xywh_iou(&d.bbox, &gt.annotations[g].bbox);
            if v >= best.0 {
                best = (v, Some(g));
            }
        }
        if let (_, Some(g)) = best {
            used[g] = true;
            tp[i] = true;
        }
    }
    tp
}

fn xywh_iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let iw = ((a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0])).max(0.0);
    let ih = ((a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let union = a[2] * a[3] + b[2] * b[3] - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// Scores every row in its own frame and builds the report rows; writes each row's COCO
/// results to `results_dir` when given.
pub fn score_rows(
    sessions: &[Session],
    rows: &[RowResult],
    results_dir: Option<&Path>,
) -> Result<Vec<ReportRow>> {
    let gt_original = coco_ground_truth(sessions, Frame::Original)?;
    let gt_upright = coco_ground_truth(sessions, Frame::Upright)?;
    if let Some(dir) = results_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        gt_original.save(dir.join("gt_original.json"))?;
        gt_upright.save(dir.join("gt_upright.json"))?;
    }
    rows.par_iter()
        .map(|row| {
            let frame = scored_frame(&row.spec.modules);
            let gt = if frame == Frame::Upright {
                &gt_upright
            } else {
                &gt_original
            };
            let name = row.spec.name.clone();
            let eval =
                evaluate(gt, &row.detections).with_context(|| format!("evaluating {name}"))?;
            let tp = true_positives(gt, &row.detections, 0.5);
            let samples = row
                .factors
                .iter()
                .zip(tp)
                .map(|(&(p_scale, p_map), is_true_positive)| FactorSample {
                    p_scale,
                    p_map,
                    is_true_positive,
                })
                .collect();
            if let Some(dir) = results_dir {
                ardet_eval::save_results(
                    dir.join(format!("{}.json", file_stem(&name))),
                    &row.detections,
                )?;
            }
            Ok(ReportRow::from_eval(name, frame, &eval).with_samples(samples))
        })
        .collect()
}

/// `SF+OC+SSD` → `sf_oc_ssd`, `ALL [depth]` → `all_depth`: lower case, every run of other
/// characters than letters and digits one `_`.
pub fn file_stem(row_name: &str) -> String {
    let mut stem = String::with_capacity(row_name.len());
    for c in row_name.chars() {
        if c.is_ascii_alphanumeric() {
            stem.push(c.to_ascii_lowercase());
        } else if !stem.ends_with('_') {
            stem.push('_');
        }
    }
    stem.trim_end_matches('_').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(PI) - PI).abs() < 1e-12);
    }

    fn ann(id: i64, image_id: i64, bbox: [f64; 4]) -> CocoAnnotation {
        CocoAnnotation {
            id,
            image_id,
            category_id: 62,
            bbox,
            area: bbox[2] * bbox[3],
            iscrowd: false,
        }
    }

    fn det(image_id: i64, bbox: [f64; 4], score: f64) -> CocoDetection {
        CocoDetection {
            image_id,
            category_id: 62,
            bbox,
            score,
        }
    }

    #[test]
    fn greedy_matching_gives_each_gt_to_the_best_scored_detection() {
        let gt = CocoInstances {
            images: vec![CocoImage {
                id: 1,
                width: None,
                height: None,
                file_name: None,
            }],
            annotations: vec![ann(1, 1, [0.0, 0.0, 10.0, 10.0])],
            categories: CocoCategory::coco80(),
        };
        // Two detections on the same GT: the higher score wins, the other is a duplicate.
        let dets = [
            det(1, [0.0, 0.0, 10.0, 9.0], 0.4),
            det(1, [1.0, 0.0, 10.0, 10.0], 0.9),
            det(1, [50.0, 50.0, 5.0, 5.0], 0.95),
        ];
        assert_eq!(true_positives(&gt, &dets, 0.5), vec![false, true, false]);
    }

    #[test]
    fn file_stems_are_plain() {
        assert_eq!(file_stem("SF+OC+SSD"), "sf_oc_ssd");
        assert_eq!(file_stem("ALL"), "all");
        assert_eq!(file_stem("SF+OC+SSD [gravity]"), "sf_oc_ssd_gravity");
    }
}
