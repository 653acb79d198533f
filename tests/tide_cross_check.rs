//! ardet-eval's TIDE breakdown equals the reference `tidecv` 1.0.1 (to 1e-9) on randomised
//! data sets: the AP, the six main errors' dAP, FalsePos/FalseNeg, the error counts and every
//! detection's outcome.
//!
//! The data sets are those of `coco_eval_cross_check.rs` (crowds, ties, empty images,
//! categories without GT, > 100 detections on an image, …) with a fraction of the detections
//! relabelled to another category, so that every TIDE error type occurs. The reference runs
//! in `tests/reference/tide_reference.py` (tidecv is pinned in
//! `scripts/requirements-nodeps.txt`); a missing interpreter or package fails the test.

use std::collections::BTreeMap;
use std::process::Command;

use ardet_eval::tide::{DetectionOutcome, TideConfig, TideError, tide};
use ardet_eval::{CocoDetection, CocoInstances, save_results};
use ardet_tests::{Rng, python};

#[path = "common/coco_sets.rs"]
mod coco_sets;

/// A data set with class confusions: 20 % of detections take another category.
fn dataset(seed: u64) -> (CocoInstances, Vec<CocoDetection>) {
    let (gt, mut dets) = coco_sets::dataset(seed);
    let cats: Vec<i64> = {
        let mut c: Vec<i64> = gt.annotations.iter().map(|a| a.category_id).collect();
        c.extend(dets.iter().map(|d| d.category_id));
        c.sort_unstable();
        c.dedup();
        c
    };
    let mut rng = Rng(seed ^ 0x7E1D_E000);
    for d in &mut dets {
        if cats.len() > 1 && rng.chance(0.2) {
            d.category_id = cats[rng.below(cats.len())];
        }
    }
    (gt, dets)
}

fn outcome_name(o: &DetectionOutcome) -> serde_json::Value {
    match o {
        DetectionOutcome::TruePositive => "TP".into(),
        DetectionOutcome::Error(e) => e.name().into(),
        DetectionOutcome::Ignored => "ignored".into(),
        DetectionOutcome::NotEvaluated => serde_json::Value::Null,
    }
}

#[test]
fn tide_equals_tidecv_on_random_sets() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/tide_reference.py");
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for seed in 0..16u64 {
        let (gt, dets) = dataset(seed);
        let (gt_path, dt_path) = (
            dir.path().join(format!("gt_{seed}.json")),
            dir.path().join(format!("dt_{seed}.json")),
        );
        gt.save(&gt_path).expect("write gt");
        save_results(&dt_path, &dets).expect("write dt");
        let out = Command::new(python())
            .arg(script)
            .arg(&gt_path)
            .arg(&dt_path)
            .output()
            .expect("python runs");
        assert!(
            out.status.success(),
            "tide_reference.py failed (run `bash scripts/python-env`):\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let reference: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("reference JSON");
        // ardet from the same files (read back, so both see the same numbers).
        let gt = CocoInstances::load(&gt_path).expect("read gt");
        let dets = ardet_eval::load_results(&dt_path).expect("read dt");
        let report = tide(&gt, &dets, TideConfig::default());
        let close = |a: f64, b: &serde_json::Value, what: &str| {
            let b = b
                .as_f64()
                .unwrap_or_else(|| panic!("seed {seed}: {what} missing"));
            assert!(
                (a - b).abs() < 1e-9,
                "seed {seed}: {what}: ardet {a}, tidecv {b}"
            );
        };
        close(report.ap, &reference["ap"], "AP");
        for e in TideError::ALL {
            close(report.main[&e], &reference["main"][e.name()], e.name());
            assert_eq!(
                report.counts[&e] as u64,
                reference["counts"][e.name()].as_u64().expect("count"),
                "seed {seed}: count of {}",
                e.name()
            );
            *seen.entry(e.name()).or_default() += report.counts[&e];
        }
        close(
            report.false_pos,
            &reference["special"]["FalsePos"],
            "FalsePos",
        );
        close(
            report.false_neg,
            &reference["special"]["FalseNeg"],
            "FalseNeg",
        );
        let ours: Vec<serde_json::Value> = report.outcomes.iter().map(outcome_name).collect();
        assert_eq!(
            serde_json::Value::Array(ours),
            reference["outcomes"],
            "seed {seed}: outcomes"
        );
    }
    // Every error type was exercised.
    for e in TideError::ALL {
        assert!(
            seen.get(e.name()).copied().unwrap_or(0) > 0,
            "no {} error",
            e.name()
        );
    }
}
