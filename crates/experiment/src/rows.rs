//! Every configuration on the detections of the one detection pass: a fresh paper pipeline
//! (fresh map) per row and session replays the recorded detections of the view the row
//! detects in, frame by frame; rows and sessions run in parallel (rayon) and are gathered in a
//! fixed order, so the output is identical for any thread count.

use anyhow::{Context, Result};
use ardet::paper::{PaperConfig, paper_pipeline};
use ardet_core::{FrameOutput, View};
use ardet_eval::CocoDetection;
use ardet_scale::ScaleFilterConfig;
use ardet_session::{RecordedDetections, RecordedDetector, Session};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::detection_pass::detect_session;
use crate::setup::{AblationSetup, RowSpec};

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

/// Runs one configuration over one session on cached detections; one output per frame.
fn run_session(
    setup: &AblationSetup,
    spec: &RowSpec,
    session: &Session,
    index: usize,
    recorded: &RecordedDetections,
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
    let view = View::of_orientation(modules.orientation);
    let mut pipeline = paper_pipeline(RecordedDetector::new(recorded, view), config)?;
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
    run_rows_from(setup, sessions, 0, progress)
}

/// [`run_rows`] on sessions whose first is session `first` of the whole set (a shard):
/// image ids, session numbers and the simulated detector's fallback seeds are global, so a
/// shard's rows are exactly the unsharded rows of its sessions.
pub fn run_rows_from(
    setup: &AblationSetup,
    sessions: &[Session],
    first: usize,
    progress: bool,
) -> Result<Vec<RowResult>> {
    Ok(run_rows_cached(setup, sessions, first, progress)?.0)
}

/// [`run_rows_from`], also returning the detection pass: `cached[2·s + v]` holds session
/// `s`'s detections in view `v` (0 original, 1 upright; empty where no row needs the view).
pub fn run_rows_cached(
    setup: &AblationSetup,
    sessions: &[Session],
    first: usize,
    progress: bool,
) -> Result<(Vec<RowResult>, Vec<RecordedDetections>)> {
    let specs = setup.row_specs();
    let jobs: Vec<(usize, usize)> = (0..specs.len())
        .flat_map(|r| (0..sessions.len()).map(move |s| (r, s)))
        .collect();
    // Pass 1: the detector, once per session and view.
    let views: Vec<(usize, View)> = (0..sessions.len())
        .flat_map(|s| View::BOTH.map(|v| (s, v)))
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
    let needed = |view: View| {
        setup
            .rows
            .iter()
            .any(|m| View::of_orientation(m.orientation) == view)
    };
    let cached: Vec<RecordedDetections> = views
        .par_iter()
        .map(|&(s, view)| {
            let out = if needed(view) {
                detect_session(setup, &sessions[s], first + s, view)
            } else {
                Ok(RecordedDetections::new())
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
                first + s,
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
                    image_id: image_id(first + s, frame.index),
                    category_id: i64::from(d.label.coco_id()),
                    bbox: d.bbox.to_xywh(),
                    score: d.p,
                });
                row.factors.push((d.p_scale, d.p_map));
                row.details.push(DetectionDetail {
                    session: first + s,
                    frame: frame.index,
                    p_l: d.p_l,
                    size: d.geometry.map(|g| (g.size_m, g.n_points)),
                });
            }
        }
    }
    Ok((rows, cached))
}
