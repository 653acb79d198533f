//! The object stage (spec §5.5) over a run: the `ALL` pipeline followed by an
//! [`ObjectTracker`] per session, on the same recorded detections as the rows, and its
//! evaluation (spec §7.6): 3D box AP at 3D IoU 0.25 and 0.5 (gravity-aligned boxes,
//! ScanNet-style), object-level precision and recall, the 2D tracking metrics (CLEAR MOT,
//! IDF1, HOTA) of the per-frame detections, and the COCO AP of `ALL+OBJ` (the object-evidence
//! re-scoring) beside `ALL`.
//!
//! Everything a session contributes is a [`SessionObjects`], which `partial.json` carries,
//! so sharded and merged runs score exactly as an unsharded one.

use anyhow::{Context, Result};
use ardet::objects::{ObjectConfig, ObjectState, ObjectTracker, TrackedObject, UpFrame};
use ardet::paper::{Modules, ObjectPipeline, PaperConfig, paper_pipeline_with_objects};
use ardet_core::nalgebra::{Isometry3, Point3, Vector3};
use ardet_core::{FrameOutput, View};
use ardet_eval::boxes3d::{GravityBox, Prediction3d, Truth3d, average_precision_3d, match_3d};
use ardet_eval::tracking::{
    TrackedBox, TrackingConfig, TrackingFrame, TrackingMetrics, evaluate_tracking,
};
use ardet_eval::{CocoDetection, CocoInstances, evaluate};
use ardet_scale::ScaleFilterConfig;
use ardet_session::{RecordedDetections, RecordedDetector, Session};
use serde::{Deserialize, Serialize};

use crate::rows::image_id;
use crate::scoring::view_gt;
use crate::setup::AblationSetup;

/// Detections with a final `p` below this are left out of the tracking metrics (a tracker
/// reports its confident tracks; COCO AP, which ranks by score, keeps every detection).
pub const TRACKING_MIN_P: f64 = 0.3;
/// The 3D IoU at which objects count as found for precision and recall.
pub const OBJECT_MATCH_IOU: f64 = 0.25;

/// One box of one frame in the tracking evaluation: `(track id, COCO category id, [x0, y0,
/// x1, y1])` in the upright view's pixels.
pub type TrackLine = (u64, u32, [f64; 4]);

/// One frame's ground truth and hypotheses for the tracking metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTracks {
    /// True objects visible in the frame (id = the session's object id).
    pub gt: Vec<TrackLine>,
    /// Detections with `p ≥` [`TRACKING_MIN_P`] whose object was confirmed in that frame
    /// (id = the object id).
    pub hyp: Vec<TrackLine>,
}

/// One object as `ardet objects` lists it and the evaluation scores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    /// The object id (never reused within a session).
    pub id: u64,
    /// COCO name of its best label.
    pub label: String,
    /// COCO id of its best label.
    pub category_id: u32,
    /// `tentative`, `confirmed` or `lost`.
    pub state: String,
    /// Confidence `E_top / (Σ E + 1)` (spec §5.5.3).
    pub score: f64,
    /// Box centre, world frame (the session's VIO world).
    pub center: [f64; 3],
    /// `[width, height, depth]`, metres.
    pub size: [f64; 3],
    /// Yaw about up, radians (`+y`-up worlds: about +y).
    pub yaw: f64,
    /// Detections associated with it.
    pub views: u64,
    /// First frame index it was seen in.
    pub first_seen: u64,
    /// Last frame index it was seen in.
    pub last_seen: u64,
}

impl ObjectRecord {
    /// The record of one tracked object.
    pub fn of(o: &TrackedObject) -> Self {
        let (label, _) = o.label();
        let b = o.bbox();
        ObjectRecord {
            id: o.id().0,
            label: label.name().to_owned(),
            category_id: label.coco_id(),
            state: o.state().name().to_owned(),
            score: o.score(),
            center: b.center.coords.into(),
            size: b.size,
            yaw: b.yaw,
            views: o.views(),
            first_seen: o.first_seen(),
            last_seen: o.last_seen(),
        }
    }

    fn gravity_box(&self) -> GravityBox {
        GravityBox {
            center: self.center,
            size: self.size,
            yaw: self.yaw,
        }
    }
}

/// A true object of a synthetic room, as a gravity-aligned box in the VIO world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthRecord {
    /// The session's object id.
    pub id: u32,
    /// COCO name.
    pub label: String,
    /// COCO id.
    pub category_id: u32,
    /// Box centre, VIO world.
    pub center: [f64; 3],
    /// `[width, height, depth]`, metres.
    pub size: [f64; 3],
    /// Yaw about +y, radians.
    pub yaw: f64,
}

/// Everything one session contributes to the objects evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionObjects {
    /// Global session index.
    pub session: usize,
    /// Per frame, in order.
    pub frames: Vec<FrameTracks>,
    /// The tracker's objects after the last frame, every state.
    pub objects: Vec<ObjectRecord>,
    /// The session's true objects that are annotated in at least one frame.
    pub truth: Vec<TruthRecord>,
    /// `ALL+OBJ`'s detections (`[image_id, category_id, x, y, w, h, score]`, upright view).
    pub rescored: Vec<(i64, i64, f64, f64, f64, f64, f64)>,
}

/// The `ALL` pipeline with an object stage over one session; `on_frame` sees each frame's
/// output and the tracker right after it.
pub fn track_session(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
    recorded: &RecordedDetections,
    rescore: bool,
    mut on_frame: impl FnMut(&FrameOutput, &ObjectTracker) -> Result<()>,
) -> Result<ObjectTracker> {
    track_session_with(
        setup,
        session,
        index,
        recorded,
        rescore,
        |_, out, pipeline| on_frame(out, &pipeline.objects),
    )
}

/// [`track_session`] whose `on_frame` sees the frame's position in `session.frames`, its
/// output and the whole pipeline right after it (the map as well as the tracker).
pub fn track_session_with(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
    recorded: &RecordedDetections,
    rescore: bool,
    mut on_frame: impl FnMut(usize, &FrameOutput, &ObjectPipeline<RecordedDetector<'_>>) -> Result<()>,
) -> Result<ObjectTracker> {
    let config = PaperConfig {
        modules: Modules::ALL,
        scale_db: setup.scale_db.clone(),
        scale_filter: ScaleFilterConfig {
            size_estimator: setup.estimators.first().copied().unwrap_or_default(),
            ..setup.scale_filter
        },
        ..PaperConfig::default()
    };
    let objects = ObjectConfig {
        rescore,
        ..ObjectConfig::default()
    };
    let detector = RecordedDetector::new(recorded, View::Upright);
    let mut pipeline = paper_pipeline_with_objects(detector, config, objects)?;
    let mut output = FrameOutput::default();
    for (i, f) in session.frames.iter().enumerate() {
        let frame = f.ar_frame(&session.intrinsics)?;
        pipeline
            .run_into(&frame, &mut output)
            .with_context(|| format!("objects: session {index}, frame {}", f.index))?;
        on_frame(i, &output, &pipeline)?;
    }
    Ok(pipeline.objects)
}

/// Runs the object stage over one session and gathers what the evaluation needs.
pub fn session_objects(
    setup: &AblationSetup,
    session: &Session,
    index: usize,
    recorded: &RecordedDetections,
) -> Result<SessionObjects> {
    let gt = view_gt(session, View::Upright, index)?;
    let mut frames = Vec::with_capacity(session.frames.len());
    let tracker = track_session(setup, session, index, recorded, false, |out, tracker| {
        let i = frames.len();
        let gt = gt[i]
            .instances
            .iter()
            .map(|g| (u64::from(g.object_id), g.category.coco_id(), xyxy(&g.bbox)))
            .collect();
        let hyp = out
            .detections
            .iter()
            .filter(|d| d.p >= TRACKING_MIN_P)
            .filter_map(|d| {
                let id = d.object?;
                let confirmed = tracker
                    .object(id)
                    .is_some_and(|o| o.state() == ObjectState::Confirmed);
                confirmed.then(|| (id.0, d.label.coco_id(), xyxy(&d.bbox)))
            })
            .collect();
        frames.push(FrameTracks { gt, hyp });
        Ok(())
    })?;
    let mut rescored = Vec::new();
    let mut frame_no = 0;
    track_session(setup, session, index, recorded, true, |out, _| {
        let id = image_id(index, session.frames[frame_no].index);
        frame_no += 1;
        for d in out.detections.iter().filter(|d| d.p >= setup.min_score) {
            let [x, y, w, h] = d.bbox.to_xywh();
            rescored.push((id, i64::from(d.label.coco_id()), x, y, w, h, d.p));
        }
        Ok(())
    })?;
    Ok(SessionObjects {
        session: index,
        frames,
        objects: tracker.objects().map(ObjectRecord::of).collect(),
        truth: truth_boxes(session, gt),
        rescored,
    })
}

fn xyxy(b: &ardet_core::BBox) -> [f64; 4] {
    [b.x0, b.y0, b.x1, b.y1]
}

/// The session's true objects with a COCO category that are annotated in some frame, as
/// gravity-aligned boxes in the VIO world: each mapped through the drift `vio_from_true` of
/// the middle frame of those it is annotated in (the drift is a few centimetres; spec §7.6).
pub fn truth_boxes(session: &Session, gt: &[ardet_session::FrameGt]) -> Vec<TruthRecord> {
    let mut out = Vec::new();
    for o in &session.objects {
        let Some(category) = o.category else { continue };
        let seen: Vec<usize> = gt
            .iter()
            .enumerate()
            .filter(|(_, f)| f.instances.iter().any(|g| g.object_id == o.id))
            .map(|(i, _)| i)
            .collect();
        let Some(&middle) = seen.get(seen.len() / 2) else {
            continue;
        };
        let drift = session
            .frames
            .get(middle)
            .and_then(|f| f.truth.as_ref())
            .map_or_else(Isometry3::identity, |t| t.vio_from_true);
        let [w, d, h] = o.extent_m;
        let centre = drift * (o.world_from_object * Point3::new(0.0, 0.5 * h, 0.0));
        let x_axis = drift * (o.world_from_object * Vector3::x());
        let frame = UpFrame::y_up();
        out.push(TruthRecord {
            id: o.id,
            label: category.name().to_owned(),
            category_id: category.coco_id(),
            center: centre.coords.into(),
            size: [w, h, d],
            yaw: frame.azimuth(&frame.horizontal(&x_axis)),
        });
    }
    out
}

/// The objects evaluation of a run (the `"objects"` key of `results.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectsSummary {
    /// Mean 3D box AP at 3D IoU 0.25 over categories with true objects (−1: none).
    pub ap25: f64,
    /// The same at 3D IoU 0.5.
    pub ap50: f64,
    /// Confirmed (or lost) objects that match a true object at 3D IoU > 0.25, one to one,
    /// over all confirmed (or lost) objects (−1: none).
    pub precision: f64,
    /// True objects matched by exactly one confirmed (or lost) object over all true objects.
    pub recall: f64,
    /// ID switches of the per-frame detections (CLEAR MOT, py-motmetrics semantics).
    pub id_switches: u64,
    /// Fragmentations of the true tracks (py-motmetrics semantics).
    pub fragmentations: u64,
    /// MOTA.
    pub mota: f64,
    /// IDF1.
    pub idf1: f64,
    /// HOTA (TrackEval semantics, averaged over α = 0.05 … 0.95).
    pub hota: f64,
    /// Confirmed or lost objects at the end of the sessions.
    pub objects: usize,
    /// True objects.
    pub true_objects: usize,
    /// COCO AP@[.5:.95] of `ALL` (upright view).
    pub coco_ap_all: f64,
    /// COCO AP@[.5:.95] of `ALL+OBJ` (upright view).
    pub coco_ap_all_obj: f64,
    /// Every tracking metric.
    pub tracking: TrackingMetrics,
}

/// Scores the sessions' object runs; `gt_upright` scores `ALL+OBJ`'s COCO AP, shown beside
/// `coco_ap_all`, the `ALL` row's.
pub fn summarise(
    sessions: &[SessionObjects],
    gt_upright: &CocoInstances,
    coco_ap_all: f64,
) -> Result<ObjectsSummary> {
    let reported = |o: &&ObjectRecord| o.state != ObjectState::Tentative.name();
    let mut predictions = Vec::new();
    let mut truth = Vec::new();
    let mut sequences = Vec::with_capacity(sessions.len());
    let mut rescored = Vec::new();
    for s in sessions {
        let scene = s.session as u64;
        predictions.extend(s.objects.iter().filter(reported).map(|o| Prediction3d {
            scene,
            category: o.category_id,
            score: o.score.clamp(0.0, 1.0),
            bbox: o.gravity_box(),
        }));
        truth.extend(s.truth.iter().map(|t| Truth3d {
            scene,
            category: t.category_id,
            bbox: GravityBox {
                center: t.center,
                size: t.size,
                yaw: t.yaw,
            },
        }));
        let boxes = |v: &[TrackLine]| -> Vec<TrackedBox> {
            v.iter()
                .map(|&(id, category, bbox)| TrackedBox { id, category, bbox })
                .collect()
        };
        sequences.push(
            s.frames
                .iter()
                .map(|f| TrackingFrame {
                    gt: boxes(&f.gt),
                    hyp: boxes(&f.hyp),
                })
                .collect::<Vec<_>>(),
        );
        rescored.extend(
            s.rescored.iter().map(
                |&(image_id, category_id, x, y, w, h, score)| CocoDetection {
                    image_id,
                    category_id,
                    bbox: [x, y, w, h],
                    score,
                },
            ),
        );
    }
    let ap25 = average_precision_3d(&predictions, &truth, 0.25)?;
    let ap50 = average_precision_3d(&predictions, &truth, 0.5)?;
    let matches = match_3d(&predictions, &truth, OBJECT_MATCH_IOU)?;
    let found = matches.iter().flatten().count();
    let ratio = |a: usize, b: usize| if b == 0 { -1.0 } else { a as f64 / b as f64 };
    let tracking = evaluate_tracking(&sequences, &TrackingConfig::default())?;
    let coco_ap_all_obj = evaluate(gt_upright, &rescored)?.summary().ap;
    Ok(ObjectsSummary {
        ap25: ap25.mean,
        ap50: ap50.mean,
        precision: ratio(found, predictions.len()),
        recall: ratio(found, truth.len()),
        id_switches: tracking.id_switches,
        fragmentations: tracking.fragmentations,
        mota: tracking.mota,
        idf1: tracking.idf1,
        hota: tracking.hota,
        objects: predictions.len(),
        true_objects: truth.len(),
        coco_ap_all,
        coco_ap_all_obj,
        tracking,
    })
}

impl ObjectsSummary {
    /// The objects table `ardet ablation` prints.
    pub fn table(&self, sessions: usize) -> String {
        let pct = |x: f64| {
            if x < 0.0 {
                "   n/a".to_owned()
            } else {
                format!("{:6.1}", 100.0 * x)
            }
        };
        let mut t = format!(
            "Objects: the object stage after ALL ({sessions} session{}; 3D boxes gravity-aligned, \
             VIO world; tracking metrics on detections with p ≥ {TRACKING_MIN_P} of confirmed objects)\n",
            if sessions == 1 { "" } else { "s" }
        );
        t.push_str(
            "  objects  true   AP25   AP50   prec    rec   MOTA   IDF1   HOTA   IDsw   Frag\n",
        );
        t.push_str(&format!(
            "  {:7} {:5} {} {} {} {} {:6.1} {} {} {:6} {:6}\n",
            self.objects,
            self.true_objects,
            pct(self.ap25),
            pct(self.ap50),
            pct(self.precision),
            pct(self.recall),
            100.0 * self.mota,
            pct(self.idf1),
            pct(self.hota),
            self.id_switches,
            self.fragmentations,
        ));
        t.push_str(&format!(
            "  COCO AP (upright view): ALL {} → ALL+OBJ {} (object-evidence re-scoring, spec §5.5.4)\n",
            pct(self.coco_ap_all).trim(),
            pct(self.coco_ap_all_obj).trim(),
        ));
        t
    }
}
