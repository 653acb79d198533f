//! ardet-eval's 12 COCO numbers equal pycocotools' (to 1e-9) on randomised data sets.
//!
//! 24 seeded data sets are written as COCO JSON into a temporary folder, evaluated by
//! `tests/reference/coco_eval.py` (pycocotools, pinned in `scripts/requirements.txt`) and by
//! `ardet_eval::evaluate` from the same files. The data sets mix crowds, tied scores, empty
//! images, images with only detections, categories with detections but no GT, GT with no
//! detections, tiny/medium/large boxes, an `area` field that differs from `w·h`, shuffled file
//! order and more than 100 detections on some images.
//!
//! The interpreter is `$ARDET_PYTHON`, else `<workspace>/.venv/bin/python` (made by
//! `scripts/python-env`); when neither exists the test fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use ardet_eval::{CocoInstances, evaluate, load_results, save_results};

#[path = "common/coco_sets.rs"]
mod coco_sets;
use coco_sets::dataset;

fn python() -> PathBuf {
    let path = match std::env::var_os("ARDET_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python")).to_owned(),
    };
    assert!(
        path.exists(),
        "no Python with pycocotools at {} (set ARDET_PYTHON or run `bash scripts/python-env`)",
        path.display()
    );
    path
}

#[test]
fn twelve_numbers_equal_pycocotools_on_random_sets() {
    const SETS: u64 = 24;
    let dir = tempfile::tempdir().expect("temp dir");
    let mut files = Vec::new();
    let mut totals = (0usize, 0usize, 0usize, 0usize);
    for seed in 0..SETS {
        let (gt, dets) = dataset(seed);
        totals.0 += gt.annotations.len();
        totals.1 += gt.annotations.iter().filter(|a| a.iscrowd).count();
        totals.2 += dets.len();
        let mut per_image = std::collections::BTreeMap::<i64, usize>::new();
        for d in &dets {
            *per_image.entry(d.image_id).or_default() += 1;
        }
        totals.3 += per_image.values().filter(|&&n| n > 100).count();
        let gt_path = dir.path().join(format!("gt_{seed:02}.json"));
        let dt_path = dir.path().join(format!("dt_{seed:02}.json"));
        gt.save(&gt_path).expect("write gt");
        save_results(&dt_path, &dets).expect("write dt");
        files.push((gt_path, dt_path));
    }
    assert!(totals.1 > 20, "too few crowds: {totals:?}");
    assert!(
        totals.3 >= 3,
        "too few images with > 100 detections: {totals:?}"
    );

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/coco_eval.py");
    let output = Command::new(python())
        .arg(script)
        .args(files.iter().flat_map(|(g, d)| [g, d]))
        .output()
        .expect("python starts");
    assert!(
        output.status.success(),
        "pycocotools failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).expect("utf-8");
    let reference: Vec<Vec<f64>> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON list of 12 numbers"))
        .collect();
    assert_eq!(reference.len(), files.len());

    let mut identical = 0;
    let mut defined = 0;
    for (seed, ((gt_path, dt_path), want)) in files.iter().zip(&reference).enumerate() {
        let gt = CocoInstances::load(gt_path).expect("read gt");
        let dets = load_results(dt_path).expect("read dt");
        let got = evaluate(&gt, &dets).expect("evaluate").summary().to_array();
        assert_eq!(want.len(), 12);
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= 1e-9,
                "set {seed}, {}: ardet {g} vs pycocotools {w}",
                ardet_eval::CocoSummary::KEYS[i]
            );
            identical += usize::from(g.to_bits() == w.to_bits());
            defined += usize::from(*w > -1.0);
        }
    }
    // most numbers must be defined, or the sets test little
    assert!(
        defined > SETS as usize * 8,
        "only {defined} defined numbers"
    );
    eprintln!(
        "{SETS} sets ({} GT, {} crowd, {} dets, {} images > 100 dets): {identical}/{} numbers bit-identical",
        totals.0,
        totals.1,
        totals.2,
        totals.3,
        SETS * 12
    );
}
