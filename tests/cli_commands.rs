//! The small commands through the binary: `ardet categories`, `ardet eval` (text, JSON, errors
//! naming the file and field), `ardet detect` (overlays, JSON lines, `--gravity` checks) and
//! `ardet import --points`. (The commands are argument parsing and printing over the
//! libraries, whose own tests check the numbers; these check what the user sees.)

use std::path::{Path, PathBuf};

use ardet_tests::WORKSPACE;
use ardet_tests::cli::ardet;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write fixture");
    p
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

#[test]
fn categories_lists_all_80_with_official_ids() {
    let (code, table, _) = ardet(&["categories"]);
    assert_eq!(code, 0);
    assert_eq!(table.lines().count(), 81);
    assert!(table.starts_with("index  id  name\n"));
    assert!(table.contains("   56  62  chair\n"));
    assert!(table.contains("   79  90  toothbrush\n"));
    let (_, json, _) = ardet(&["categories", "--json"]);
    assert!(
        json.lines()
            .any(|l| l == r#"{"index":60,"id":67,"name":"dining table"}"#)
    );
}

const GT: &str = r#"{"images":[{"id":1},{"id":2}],
    "annotations":[{"id":1,"image_id":1,"category_id":1,"bbox":[0,0,10,10],"area":100,"iscrowd":0},
                   {"id":2,"image_id":2,"category_id":1,"bbox":[0,0,100,100],"area":10000,"iscrowd":0}],
    "categories":[{"id":1,"name":"person"}]}"#;

#[test]
fn eval_prints_the_pycocotools_lines_and_json() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gt = write(dir.path(), "gt.json", GT);
    let dt = write(
        dir.path(),
        "dt.json",
        r#"[{"image_id":1,"category_id":1,"bbox":[0,0,10,10],"score":0.9},
            {"image_id":2,"category_id":1,"bbox":[500,500,100,100],"score":0.8}]"#,
    );
    let (code, text, err) = ardet(&["eval", "--gt", s(&gt), "--dt", s(&dt)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(text.lines().count(), 12);
    // One of two found, perfect precision up to recall .5: AP = 51/101.
    assert!(text.starts_with(
        " Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 0.505\n"
    ));
    assert!(text.contains(
        " Average Recall     (AR) @[ IoU=0.50:0.95 | area= large | maxDets=100 ] = 0.000\n"
    ));
    let (_, json, _) = ardet(&["eval", "--gt", s(&gt), "--dt", s(&dt), "--json"]);
    assert!(json.starts_with("{\"AP\":0.50495049504950"), "{json}");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert_eq!(v.as_object().map(|o| o.len()), Some(12));
}

#[test]
fn eval_errors_name_the_file_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gt = write(dir.path(), "gt.json", GT);
    let dt = write(
        dir.path(),
        "dt.json",
        r#"[{"image_id":9,"category_id":1,"bbox":[0,0,10,10],"score":0.9}]"#,
    );
    let (code, _, err) = ardet(&["eval", "--gt", s(&gt), "--dt", s(&dt)]);
    assert_eq!(code, 1);
    assert!(
        err.contains("dt.json: results[0].image_id: image 9"),
        "{err}"
    );
    let bad = write(
        dir.path(),
        "bad.json",
        r#"[{"image_id":1,"category_id":1,"bbox":[0,0,-1,10],"score":0.9}]"#,
    );
    let (code, _, err) = ardet(&["eval", "--gt", s(&gt), "--dt", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.json: [0].bbox: negative size"), "{err}");
}

#[test]
fn detect_writes_overlays_and_json_lines() {
    let dir = tempfile::tempdir().expect("tempdir");
    let photo = dir.path().join("grey.png");
    image::RgbImage::from_pixel(64, 32, image::Rgb([90, 90, 90]))
        .save(&photo)
        .expect("write photo");
    let model = Path::new(WORKSPACE).join("fixtures/onnx/tiny_ultralytics.onnx");
    let out = dir.path().join("out");
    let (code, json, err) = ardet(&[
        "detect",
        "--model",
        s(&model),
        s(&photo),
        "--out",
        s(&out),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(json.trim()).expect("one JSON line");
    assert_eq!(v["roll_deg"], 0.0);
    assert_eq!(v["detections"][0]["label"], "chair");
    let overlay = image::open(out.join("grey_detections.png"))
        .expect("overlay written")
        .to_rgb8();
    assert_eq!(overlay.dimensions(), (64, 32));
    // The chair box's bottom edge (y = 13) is drawn in the chair's colour, not the photo's grey.
    assert_ne!(overlay.get_pixel(20, 13).0, [90, 90, 90]);
    // Gravity along +x: a quarter turn first, boxes back in the photo (roll 90°).
    let (code, json, err) = ardet(&[
        "detect",
        "--model",
        s(&model),
        s(&photo),
        "--gravity",
        "1,0,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(json.trim()).expect("one JSON line");
    assert!((v["roll_deg"].as_f64().expect("roll") - 90.0).abs() < 1e-9);
    for (bad, needle) in [
        ("1,2", "expected gx,gy,gz, got 2 values"),
        ("0,0,0", "finite and non-zero"),
        ("nan,1,0", "finite and non-zero"),
    ] {
        let (code, _, err) = ardet(&["detect", "--model", s(&model), s(&photo), "--gravity", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains(needle), "{bad}: {err}");
    }
}

#[test]
fn import_points_takes_all_or_a_count() {
    let (code, _, err) = ardet(&["import", "realdata", "x", "--out", "y", "--points", "many"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("\"many\" is neither `all` nor a number of points"),
        "{err}"
    );
}
