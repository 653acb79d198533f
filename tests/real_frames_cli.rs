//! `ardet study sizes` and the ablation on imported real frames, and the size-estimator and
//! geometry options on synthetic sessions: the command-line contracts. The real-data tests
//! read `../shared/realdata` beside the workspace and fail when it is missing.

use std::path::{Path, PathBuf};

use ardet_tests::cli::{ardet, realdata};

fn imported(tmp: &Path) -> PathBuf {
    let out = tmp.join("real");
    let (code, _, stderr) = ardet(&[
        "import",
        "realdata",
        realdata().to_str().expect("UTF-8 path"),
        "--out",
        out.to_str().expect("UTF-8 path"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    out
}

#[test]
fn study_sizes_prints_the_json_schema_and_writes_the_plot() {
    let tmp = tempfile::tempdir().unwrap();
    let real = imported(tmp.path());
    let out = tmp.path().join("study");
    let (code, stdout, stderr) = ardet(&[
        "study",
        "sizes",
        "--from",
        real.to_str().unwrap(),
        "--points",
        "100,300",
        "--trials",
        "5",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
    let s = &json["scannet"]["gravity"]["depth_map"]["untruncated"];
    assert_eq!(s["n"], 6, "{s}");
    assert!(s["height_iqr"].as_array().is_some_and(|q| q.len() == 2));
    assert!(json["sunrgbd"]["paper"]["300"]["all"]["few_points_fraction"].is_f64());
    assert!(
        json["sunrgbd"]["paper"].get("1000").is_none(),
        "only the counts asked for"
    );
    let png = image::open(out.join("sizes_scatter.png")).expect("a PNG");
    assert!(png.width() > 500);
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(on_disk, json);

    // The table names every data set and subset; bad options and folders are one-line errors.
    let (code, table, _) = ardet(&[
        "study",
        "sizes",
        "--from",
        real.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    for part in [
        "sunrgbd (all)",
        "scannet (untruncated)",
        "depth_map",
        "in DB",
    ] {
        assert!(table.contains(part), "{part} missing from\n{table}");
    }
    let (code, _, stderr) = ardet(&[
        "study",
        "sizes",
        "--from",
        tmp.path().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("no session folder"), "{stderr}");
    let (code, _, stderr) = ardet(&[
        "study",
        "sizes",
        "--from",
        real.to_str().unwrap(),
        "--trials",
        "0",
    ]);
    assert_eq!((code, stderr.lines().count()), (1, 1), "{stderr}");
    // The one-command form imports into a temporary folder and gives the same numbers.
    let (code, direct, stderr) = ardet(&[
        "study",
        "sizes",
        "--realdata",
        realdata().to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(direct, table);
}

#[test]
fn ablation_on_real_frames_lists_every_detection() {
    let tmp = tempfile::tempdir().unwrap();
    let real = imported(tmp.path());
    let out = tmp.path().join("ablation");
    // The simulated detector perceives the imported ground truth; the listing shows what the
    // stages do to each of its boxes.
    let (code, stdout, stderr) = ardet(&[
        "ablation",
        "--from",
        real.to_str().unwrap(),
        "--list-detections",
        "--geometry",
        "depth",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("Detections of ALL"), "{stdout}");
    assert!(stdout.contains("scannet_scene0000_00"));
    let tsv = std::fs::read_to_string(out.join("detections_all.tsv")).unwrap();
    let mut lines = tsv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("row\tsession\tframe\tlabel\tp_l\tp_scale")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    assert!(!rows.is_empty());
    assert!(
        rows.iter()
            .all(|r| r.len() == 15 && (r[11] == "TP" || r[11] == "FP"))
    );
    let summary = stdout
        .lines()
        .find(|l| l.contains(" detections: "))
        .unwrap();
    assert!(
        summary.contains(&format!("{} detections", rows.len())),
        "{summary}"
    );
}

#[test]
fn estimators_run_side_by_side_and_depth_needs_depth_maps() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ablation");
    let (code, stdout, stderr) = ardet(&[
        "ablation",
        "--sessions",
        "1",
        "--frames",
        "4",
        "--geometry",
        "depth",
        "--size-estimator",
        "all",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    for row in [
        "SF+OC+SSD [paper]",
        "SF+OC+SSD [depth]",
        "ALL [gravity]",
        "OSM+OC+SSD ",
    ] {
        assert!(stdout.contains(row), "{row} missing:\n{stdout}");
    }
    assert!(
        !stdout.contains("OSM+OC+SSD [paper]"),
        "the map does not depend on the estimator"
    );
    assert!(out.join("results/all_gravity.json").is_file());
    // Recorded sessions without depth maps: the frame is named, nothing is scored.
    let data = tmp.path().join("data");
    let (code, _, stderr) = ardet(&[
        "synth",
        "--rooms",
        "1",
        "--frames",
        "2",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = ardet(&[
        "ablation",
        "--from",
        data.to_str().unwrap(),
        "--geometry",
        "depth",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("has no depth image"), "{stderr}");
    let (code, _, stderr) = ardet(&["ablation", "--size-estimator", "paper,euclid"]);
    assert_eq!(code, 2, "clap usage error");
    assert!(stderr.contains("gravity"), "{stderr}");
}
