//! The one detection pass: the configured detector on every frame of a session, once per view
//! (original, and upright through the orientation stage), recorded as
//! [`RecordedDetections`] — the same record `detections.jsonl` holds. Every row of the
//! ablation replays these instead of running the detector again.

use anyhow::{Context, Result, bail};
use ardet::orient::{GravityOrientation, OrientConfig};
use ardet_core::View;
use ardet_session::detections::record_frames;
use ardet_session::{RecordedDetections, Session};
use ardet_synth::sim_detector::record_view;

use crate::scoring::view_gt;
use crate::setup::{AblationSetup, DetectorChoice};

/// The detector's output on every frame of one session in `view`: the upright view is what
/// the orientation stage with default settings makes of each frame's gravity.
pub fn detect_session(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
    view: View,
) -> Result<RecordedDetections> {
    let context = || format!("session {index}");
    match &setup.detector {
        DetectorChoice::Sim(params) => {
            // Checked here for the harness's own message.
            view_gt(session, view, index)?;
            Ok(record_view(params, session, index, view).with_context(context)?)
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
            let orientation =
                (view == View::Upright).then(|| GravityOrientation::new(OrientConfig::default()));
            Ok(record_frames(orientation, detector, session, view).with_context(context)?)
        }
        DetectorChoice::Recorded(recorded) => {
            let recorded = recorded
                .get(index)
                .with_context(|| format!("no recorded detections for session {index}"))?;
            let mut out = RecordedDetections::new();
            for f in &session.frames {
                let detections = recorded.get(view, f.index).with_context(|| {
                    format!(
                        "session {index}: detections.jsonl has no {view} detections for frame {}",
                        f.index
                    )
                })?;
                out.insert(view, f.index, detections.to_vec());
            }
            Ok(out)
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
    for view in View::BOTH {
        recorded.extend(detect_session(setup, session, index, view)?);
    }
    Ok(recorded)
}
