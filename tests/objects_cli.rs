//! `ardet objects` and `ardet soak` (issue 11): the command-line contracts, their errors, and
//! the object stage over the three posed ScanNet frames of `../shared/realdata` (read beside
//! the workspace; the test fails when it is missing).

use std::path::Path;

use ardet_tests::cli::{ardet, realdata};

fn synth_session(dir: &Path) -> std::path::PathBuf {
    let data = dir.join("data");
    let (code, _, stderr) = ardet(&[
        "synth",
        "--rooms",
        "1",
        "--seed",
        "3",
        "--frames",
        "30",
        "--width",
        "160",
        "--height",
        "120",
        "--images",
        "--out",
        data.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    data.join("room_00")
}

#[test]
fn objects_lists_every_object_beside_the_truth_and_writes_the_figures() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let session = synth_session(tmp.path());
    let s = session.to_str().expect("UTF-8");
    let (code, stdout, stderr) = ardet(&["objects", "--session", s, "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON document");
    assert_eq!(json["frames"], 30);
    assert_eq!(json["truth_source"], "synthetic");
    let objects = json["objects"].as_array().expect("objects");
    assert!(!objects.is_empty() && !json["truth"].as_array().expect("truth").is_empty());
    let mut last = -1i64;
    for o in objects {
        for key in ["id", "label", "state", "center", "size", "yaw", "views"] {
            assert!(!o[key].is_null(), "{key} missing in {o}");
        }
        let id = o["id"].as_i64().expect("id");
        assert!(id > last, "ids increase");
        last = id;
        assert!(["tentative", "confirmed", "lost"].contains(&o["state"].as_str().expect("state")));
    }
    assert!(objects.iter().any(|o| o["state"] == "confirmed"));

    let out = tmp.path().join("objs");
    let (code, table, stderr) = ardet(&[
        "objects",
        "--session",
        s,
        "--out",
        out.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(table.contains("true objects:"), "{table}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("objects.json")).expect("file"))
            .expect("JSON");
    assert_eq!(written, json, "objects.json holds what --json prints");
    let overlay = std::fs::read_dir(&out)
        .expect("out")
        .filter_map(|e| e.ok())
        .find(|e| e.file_name().to_string_lossy().starts_with("overlay_"))
        .expect("an overlay PNG");
    let img = image::open(overlay.path()).expect("PNG");
    assert_eq!((img.width(), img.height()), (160, 120));
    let top = image::open(out.join("top_down.png")).expect("PNG");
    assert_eq!(top.width(), 720);
}

#[test]
fn objects_refuses_bad_sessions_by_name() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let missing = tmp.path().join("no_such_session");
    let (code, _, stderr) = ardet(&["objects", "--session", missing.to_str().expect("UTF-8")]);
    assert_ne!(code, 0);
    assert!(stderr.contains("no_such_session"), "{stderr}");
    // A folder of two sessions is not one session.
    let data = tmp.path().join("two");
    let (code, _, stderr) = ardet(&[
        "synth",
        "--rooms",
        "2",
        "--frames",
        "3",
        "--width",
        "96",
        "--height",
        "72",
        "--out",
        data.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = ardet(&["objects", "--session", data.to_str().expect("UTF-8")]);
    assert_ne!(code, 0);
    assert!(stderr.contains("takes one session folder"), "{stderr}");
}

#[test]
fn soak_prints_one_json_line_per_minute_within_the_budget() {
    let (code, stdout, stderr) = ardet(&["soak", "--minutes", "1", "--budget", "300", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let m: serde_json::Value = serde_json::from_str(lines[0]).expect("JSON");
    for key in ["minute", "superpoints", "objects", "rss_bytes", "frame_us"] {
        assert!(m[key].is_number(), "{key} missing: {m}");
    }
    assert_eq!(m["minute"], 1);
    let sp = m["superpoints"].as_u64().expect("count");
    assert!(sp > 0 && sp <= 300, "{m}");
    assert!(m["objects"].as_u64().expect("count") <= 300, "{m}");
    for bad in [["--minutes", "0"], ["--budget", "0"]] {
        let (code, _, stderr) = ardet(&["soak", bad[0], bad[1]]);
        assert_ne!(code, 0, "{bad:?}");
        assert!(
            stderr.contains("minutes") || stderr.contains("max_superpoints"),
            "{bad:?}: {stderr}"
        );
    }
}

/// The object stage over the three posed ScanNet frames, detected by YOLOX-Nano: the true
/// boxes come from annotations.json (tiny, but real data).
#[test]
fn objects_runs_over_the_scannet_frames_beside_their_true_boxes() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let real = tmp.path().join("real");
    let (code, _, stderr) = ardet(&[
        "import",
        "scannet",
        realdata().to_str().expect("UTF-8"),
        "--out",
        real.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let model = Path::new(ardet_tests::WORKSPACE).join("../shared/models/yolox_nano_416.onnx");
    assert!(model.is_file(), "{} is missing", model.display());
    let (code, stdout, stderr) = ardet(&[
        "objects",
        "--session",
        real.join("scannet_scene0000_00").to_str().expect("UTF-8"),
        "--detector",
        &format!("onnx:{}", model.display()),
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(json["frames"], 3);
    assert_eq!(json["truth_source"], "annotations.json");
    let truth = json["truth"].as_array().expect("truth");
    assert!(truth.iter().any(|t| t["label"] == "couch"), "{truth:?}");
    assert!(truth.iter().any(|t| t["label"] == "tv"), "{truth:?}");
}
