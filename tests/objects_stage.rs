//! The object stage end to end on synthetic sessions (issue 11): with it, every factor and
//! `p` of the paper's pipeline stay bit-identical (only `object` is set); the `ALL+OBJ`
//! re-scoring changes `p` but not a single association; and a state saved mid-session and
//! loaded back continues exactly as the uninterrupted run.

use ardet::core::{FrameOutput, FusedDetection, View};
use ardet::objects::ObjectConfig;
use ardet::paper::{Modules, PaperConfig, paper_pipeline, paper_pipeline_with_objects};
use ardet::state::{load_state, save_state};
use ardet_experiment::DataSpec;
use ardet_experiment::detection_pass::detect_session;
use ardet_session::{RecordedDetections, RecordedDetector, Session};

fn sessions() -> (
    ardet_experiment::AblationSetup,
    Vec<(Session, RecordedDetections)>,
) {
    let spec = DataSpec {
        sessions: 2,
        seed: 5,
        frames: Some(40),
        size: Some((160, 120)),
        ..DataSpec::default()
    };
    let setup = spec.setup().expect("setup");
    let sessions = spec.sessions(&spec.synth_config()).expect("sessions");
    let with_detections = sessions
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let d = detect_session(&setup, &s, i, View::Upright).expect("detections");
            (s, d)
        })
        .collect();
    (setup, with_detections)
}

fn config(setup: &ardet_experiment::AblationSetup) -> PaperConfig {
    PaperConfig {
        modules: Modules::ALL,
        scale_db: setup.scale_db.clone(),
        ..PaperConfig::default()
    }
}

fn run_all(
    setup: &ardet_experiment::AblationSetup,
    session: &Session,
    recorded: &RecordedDetections,
    rescore: Option<bool>,
) -> Vec<Vec<FusedDetection>> {
    let detector = RecordedDetector::new(recorded, View::Upright);
    let mut out = FrameOutput::default();
    let mut frames = Vec::new();
    match rescore {
        None => {
            let mut p = paper_pipeline(detector, config(setup)).expect("pipeline");
            for f in &session.frames {
                p.run_into(&f.ar_frame(&session.intrinsics).expect("frame"), &mut out)
                    .expect("run");
                frames.push(out.detections.clone());
            }
        }
        Some(rescore) => {
            let objects = ObjectConfig {
                rescore,
                ..ObjectConfig::default()
            };
            let mut p =
                paper_pipeline_with_objects(detector, config(setup), objects).expect("pipeline");
            for f in &session.frames {
                p.run_into(&f.ar_frame(&session.intrinsics).expect("frame"), &mut out)
                    .expect("run");
                frames.push(out.detections.clone());
            }
        }
    }
    frames
}

#[test]
fn the_object_stage_changes_nothing_but_the_object_id() {
    let (setup, sessions) = sessions();
    let mut with_objects = 0;
    for (session, recorded) in &sessions {
        let paper = run_all(&setup, session, recorded, None);
        let objects = run_all(&setup, session, recorded, Some(false));
        assert_eq!(paper.len(), objects.len());
        for (a, b) in paper.iter().zip(&objects) {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.object, None);
                with_objects += usize::from(y.object.is_some());
                assert_eq!(FusedDetection { object: None, ..*y }, *x);
                assert!(y.object.is_some() || y.geometry.is_none() || y.p < 0.2);
            }
        }
    }
    assert!(
        with_objects > 100,
        "only {with_objects} detections joined objects"
    );
}

#[test]
fn rescoring_changes_p_but_no_association() {
    let (setup, sessions) = sessions();
    let mut changed = 0;
    for (session, recorded) in &sessions {
        let plain = run_all(&setup, session, recorded, Some(false));
        let rescored = run_all(&setup, session, recorded, Some(true));
        for (a, b) in plain.iter().zip(&rescored) {
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.object, y.object);
                assert!(y.p <= x.p && (0.0..=1.0).contains(&y.p));
                changed += usize::from(x.p != y.p);
            }
        }
    }
    assert!(changed > 100);
}

#[test]
fn a_state_saved_mid_session_continues_exactly() {
    let (setup, sessions) = sessions();
    let (session, recorded) = &sessions[0];
    let whole = run_all(&setup, session, recorded, Some(false));
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("state.ardetmap");
    let detector = RecordedDetector::new(recorded, View::Upright);
    let mut p = paper_pipeline_with_objects(detector, config(&setup), ObjectConfig::default())
        .expect("pipeline");
    let mut out = FrameOutput::default();
    let half = session.frames.len() / 2;
    let mut resumed = Vec::new();
    for (i, f) in session.frames.iter().enumerate() {
        if i == half {
            let map = p.map.as_ref().expect("ALL has a map");
            save_state(&path, map, Some(&p.objects)).expect("save");
            // Replace the live state by what the file holds.
            let (map, objects) = load_state(&path).expect("load");
            assert_eq!(Some(&map), p.map.as_ref());
            let objects = objects.expect("the object section");
            assert_eq!(objects, p.objects);
            p.map = Some(map);
            p.objects = objects;
        }
        p.run_into(&f.ar_frame(&session.intrinsics).expect("frame"), &mut out)
            .expect("run");
        resumed.push(out.detections.clone());
    }
    assert_eq!(resumed, whole);
}
