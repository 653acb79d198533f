//! `--rerun FILE.rrd` end to end (feature `rerun`): `ardet synth`, `ardet ablation`,
//! `ardet replay` and `ardet detect` (the shared YOLOX model on a shared photo) write recordings that rerun's own decoder (the pinned `rerun-sdk` wheel,
//! through `tests/reference/rerun_readback.py`) reads back with the entity paths, frames and
//! values of the commands' own JSON and TSV outputs; bad paths and failed commands leave
//! nothing behind.
//!
//! The interpreter is `$ARDET_PYTHON`, else `<workspace>/.venv/bin/python` (made by
//! `bash scripts/python-env`); without it, or without the wheel, the test fails.
#![cfg(feature = "rerun")]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn ardet(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ardet"))
        .args(args)
        .output()
        .expect("ardet starts");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

fn ok(args: &[&str]) -> String {
    let (code, stdout, stderr) = ardet(args);
    assert_eq!(code, 0, "ardet {args:?} failed:\n{stderr}");
    stdout
}

/// The recording as `rerun_readback.py` prints it.
fn read_back(rrd: &Path) -> Value {
    let python = std::env::var_os("ARDET_PYTHON").map_or_else(
        || Path::new(WORKSPACE).join(".venv/bin/python"),
        PathBuf::from,
    );
    assert!(
        python.exists(),
        "no Python at {} (set ARDET_PYTHON or run `bash scripts/python-env`, which installs rerun-sdk==0.36.3)",
        python.display()
    );
    let out = Command::new(&python)
        .arg(Path::new(WORKSPACE).join("tests/reference/rerun_readback.py"))
        .arg(rrd)
        .output()
        .expect("python starts");
    assert!(
        out.status.success(),
        "{} could not read {} back (is rerun-sdk==0.36.3 installed? `bash scripts/python-env`):\n{}",
        python.display(),
        rrd.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(v["version"], "0.36.3", "the decoder is the pinned wheel");
    assert_eq!(v["recordings"][0]["application_id"], "ardet");
    v
}

/// `entity`'s rows by frame index.
fn frames<'a>(v: &'a Value, entity: &str) -> &'a serde_json::Map<String, Value> {
    v["entities"][entity]["frames"]
        .as_object()
        .unwrap_or_else(|| panic!("no frames of {entity}"))
}

fn json_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .expect("readable")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1.0)
}

#[test]
fn synth_and_ablation_recordings_hold_the_sessions_outputs() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| tmp.path().join(name).to_str().expect("UTF-8").to_owned();
    let small = ["--frames", "6", "--width", "160", "--height", "120"];
    let mut args = vec![
        "synth",
        "--rooms",
        "1",
        "--seed",
        "3",
        "--images",
        "--detections",
    ];
    let (data, synth_rrd) = (p("data"), p("synth.rrd"));
    args.extend(small.iter().chain(&["--out", &data, "--rerun", &synth_rrd]));
    ok(&args);
    let v = read_back(Path::new(&synth_rrd));
    let session = Path::new(&data).join("room_00");
    let header: Value =
        serde_json::from_str(&std::fs::read_to_string(session.join("session.json")).expect("file"))
            .expect("JSON");
    let k = &header["intrinsics"];
    let lines = json_lines(&session.join("frames.jsonl"));
    assert_eq!(lines.len(), 6);

    let camera = frames(&v, "/room_00/world/camera");
    assert_eq!(camera.len(), lines.len(), "one camera per frame");
    for line in &lines {
        let row = &camera[&line["index"].to_string()];
        let m = &row["Pinhole:image_from_camera"][0];
        assert!(
            close(f(&m[0]), f(&k["fx"])) && close(f(&m[4]), f(&k["fy"])),
            "{m} vs {k}"
        );
        assert!(
            close(f(&m[6]), f(&k["cx"])) && close(f(&m[7]), f(&k["cy"])),
            "{m} vs {k}"
        );
        assert_eq!(
            row["Pinhole:resolution"][0],
            serde_json::json!([160.0, 120.0])
        );
        assert!(close(f(&row["time"]), f(&line["timestamp_s"])), "{row}");
    }
    let points = frames(&v, "/room_00/world/points");
    let images = frames(&v, "/room_00/world/camera/image");
    let upright = frames(&v, "/room_00/world/upright/image");
    for line in &lines {
        let i = line["index"].to_string();
        let n = points[&i]["Points3D:positions"]
            .as_array()
            .expect("points")
            .len();
        assert_eq!(
            n,
            line["points_in_world"].as_array().expect("points").len(),
            "frame {i}"
        );
        for (what, row) in [("image", &images[&i]), ("upright image", &upright[&i])] {
            assert_eq!(
                row["EncodedImage:media_type"],
                serde_json::json!(["image/jpeg"])
            );
            let bytes = row["EncodedImage:blob"].as_u64().unwrap_or(0);
            assert!(
                bytes > 500,
                "frame {i}: the {what} is a JPEG of {bytes} bytes"
            );
        }
    }
    let gt: Value = serde_json::from_str(
        &std::fs::read_to_string(session.join("gt_original.json")).expect("gt_original.json"),
    )
    .expect("COCO");
    let gt_boxes = frames(&v, "/room_00/world/camera/gt");
    for line in &lines {
        let id = &line["index"];
        let want = gt["annotations"].as_array().expect("annotations").iter();
        let want = want.filter(|a| &a["image_id"] == id).count();
        let got = gt_boxes[&id.to_string()]["Boxes2D:labels"]
            .as_array()
            .map_or(0, Vec::len);
        assert_eq!(got, want, "ground truth of frame {id}");
    }

    // The ALL row of the ablation on the recorded detections, against its own listing.
    let (abl, abl_rrd) = (p("abl"), p("abl.rrd"));
    ok(&[
        "ablation",
        "--from",
        &data,
        "--detector",
        "recorded",
        "--out",
        &abl,
        "--list-detections",
        "--rerun",
        &abl_rrd,
    ]);
    let v = read_back(Path::new(&abl_rrd));
    let tsv = std::fs::read_to_string(Path::new(&abl).join("detections_all.tsv")).expect("tsv");
    let rows: Vec<Vec<&str>> = tsv
        .lines()
        .skip(1)
        .map(|l| l.split('\t').collect())
        .collect();
    let dets = frames(&v, "/room_00/world/upright/detections");
    assert_eq!(dets.len(), lines.len(), "detections logged every frame");
    let mut with_geometry = 0;
    for line in &lines {
        let i = line["index"].to_string();
        // (label, p_l, p_scale, p_map, p) of the listing and of the recording, sorted.
        let mut want: Vec<String> = rows
            .iter()
            .filter(|r| r[0] == "ALL" && r[1] == "room_00" && r[2] == i)
            .map(|r| r[3..8].join(" "))
            .collect();
        with_geometry += rows
            .iter()
            .filter(|r| r[0] == "ALL" && r[2] == i && !r[10].is_empty())
            .count();
        let row = &dets[&i];
        let n = row["label"].as_array().map_or(0, Vec::len);
        let mut got: Vec<String> = (0..n)
            .map(|j| {
                let key = |k: &str| match &row[k][j] {
                    Value::String(s) => s.clone(),
                    x => f(x).to_string(),
                };
                ["label", "p_l", "p_scale", "p_map", "p"].map(key).join(" ")
            })
            .collect();
        want.sort();
        got.sort();
        assert_eq!(
            got, want,
            "frame {i}: every detection with every factor, exactly"
        );
        if n > 0 {
            assert_eq!(row["Boxes2D:labels"].as_array().expect("labels").len(), n);
        }
    }
    assert!(with_geometry > 0, "some detections have geometry");
    let last = (lines.len() - 1).to_string();
    let sp = &frames(&v, "/room_00/world/superpoints")[&last];
    let n_sp = sp["Points3D:positions"]
        .as_array()
        .expect("superpoints")
        .len();
    assert!(
        n_sp > 0 && n_sp <= with_geometry,
        "{n_sp} superpoints of {with_geometry}"
    );
    assert_eq!(sp["label"].as_array().expect("labels").len(), n_sp);

    // The objects at the last frame are `ardet objects`' (the same stage on the same input).
    let listed: Value = serde_json::from_str(&ok(&[
        "objects",
        "--session",
        session.to_str().expect("UTF-8"),
        "--detector",
        "recorded",
        "--json",
    ]))
    .expect("JSON");
    let listed = listed["objects"].as_array().expect("objects");
    assert!(!listed.is_empty(), "the session has objects");
    let boxes = &frames(&v, "/room_00/world/objects")[&last];
    assert_eq!(
        boxes["Boxes3D:half_sizes"].as_array().expect("boxes").len(),
        listed.len()
    );
    for (j, o) in listed.iter().enumerate() {
        for key in ["id", "label", "center", "size", "yaw"] {
            assert_eq!(boxes[key][j], o[key], "object {j}: {key}");
        }
    }
}

#[test]
fn replay_recording_holds_every_factor_of_the_printed_lines() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let stream = tmp.path().join("stream.jsonl");
    std::fs::write(
        &stream,
        r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.8,"loc":[0,0,2],"size":[0.7,0.9]},{"label":"couch","p":0.4}]}
{"camera_center":[2,0,2],"detections":[{"label":62,"p":0.6,"loc":[0,0,2],"size":[5.0,0.9]}]}
"#,
    )
    .expect("write");
    let rrd = tmp.path().join("replay.rrd");
    let stdout = ok(&[
        "replay",
        stream.to_str().expect("UTF-8"),
        "--rerun",
        rrd.to_str().expect("UTF-8"),
    ]);
    let printed: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    let v = read_back(&rrd);
    let camera = frames(&v, "/world/camera");
    assert_eq!(
        camera["1"]["Transform3D:translation"][0],
        serde_json::json!([2.0, 0.0, 2.0])
    );
    let dets = frames(&v, "/world/detections");
    for (frame, det) in [(0u64, 0u64), (1, 0)] {
        let line = printed
            .iter()
            .find(|l| l["frame"] == frame && l["det"] == det)
            .expect("printed");
        let row = &dets[&frame.to_string()];
        assert_eq!(
            row["det"],
            serde_json::json!([det]),
            "only detections with geometry"
        );
        for key in ["label", "p_l", "p_scale", "p_map", "p"] {
            assert_eq!(row[key][0], line[key], "frame {frame}: {key}");
        }
    }
    let sp = &frames(&v, "/world/superpoints")["1"];
    assert_eq!(
        sp["label"],
        serde_json::json!(["chair"]),
        "one chair seen twice"
    );
}

#[test]
fn bad_rerun_paths_and_failed_commands_leave_nothing_behind() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| tmp.path().join(name).to_str().expect("UTF-8").to_owned();
    let out = p("out");
    let synth = [
        "synth", "--rooms", "1", "--frames", "2", "--width", "32", "--height", "32",
    ];
    for (rrd, needle) in [
        (p("missing/s.rrd"), "does not exist"),
        (p("s.txt"), "must end in .rrd"),
    ] {
        let mut args = synth.to_vec();
        args.extend(["--out", &out, "--rerun", &rrd]);
        let (code, _, stderr) = ardet(&args);
        assert_eq!(code, 1, "{stderr}");
        assert!(stderr.contains(needle) && stderr.contains(&rrd), "{stderr}");
    }
    // A replay that fails on its second line after logging the first.
    let stream = p("bad.jsonl");
    std::fs::write(
        &stream,
        "{\"camera_center\":[0,0,0],\"detections\":[]}\n{\"camera_center\":[0,0]}\n",
    )
    .expect("write");
    let (code, _, stderr) = ardet(&["replay", &stream, "--rerun", &p("r.rrd")]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("line 2"), "{stderr}");
    // An ablation whose sessions do not exist.
    let (code, _, stderr) = ardet(&[
        "ablation",
        "--from",
        &p("nothing"),
        "--out",
        &out,
        "--rerun",
        &p("a.rrd"),
    ]);
    assert_eq!(code, 1, "{stderr}");
    let mut left: Vec<String> = std::fs::read_dir(tmp.path())
        .expect("readable")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["bad.jsonl"], "no .rrd, no temporary file, no --out");
}

#[test]
fn detect_recording_holds_the_photos_and_their_detections() {
    let shared = Path::new(WORKSPACE).join("../shared");
    let model = shared.join("models/yolox_nano_416.onnx");
    let photo = shared.join("images/jetson-inference_room_0.jpg");
    assert!(
        model.is_file() && photo.is_file(),
        "{} and {} are needed (../shared beside the workspace)",
        model.display(),
        photo.display()
    );
    let tmp = tempfile::tempdir().expect("tempdir");
    let rrd = tmp.path().join("detect.rrd");
    let s = |p: &Path| p.to_str().expect("UTF-8").to_owned();
    let stdout = ok(&[
        "detect",
        "--model",
        &s(&model),
        &s(&photo),
        "--gravity",
        "1,0,0",
        "--json",
        "--rerun",
        &s(&rrd),
    ]);
    let printed: Value = serde_json::from_str(stdout.trim()).expect("one JSON line");
    let v = read_back(&rrd);
    let row = &frames(&v, "/world/upright/detections")["0"];
    let dets = printed["detections"].as_array().expect("detections");
    assert!(!dets.is_empty(), "the photo has detections");
    for (j, d) in dets.iter().enumerate() {
        assert_eq!(row["label"][j], d["label"], "detection {j}");
        assert_eq!(row["p"][j], d["p"], "detection {j}");
        assert_eq!(row["p_scale"][j], 1.0, "no scale filter on a lone photo");
    }
    // Held in landscape (gravity along +x): the upright canvas is the photo turned.
    let camera = &frames(&v, "/world/camera")["0"]["Pinhole:resolution"][0];
    let upright = &frames(&v, "/world/upright")["0"]["Pinhole:resolution"][0];
    assert_eq!(
        (&camera[0], &camera[1]),
        (&upright[1], &upright[0]),
        "{camera} vs {upright}"
    );
    let image = &frames(&v, "/world/camera/image")["0"];
    assert_eq!(
        image["EncodedImage:media_type"],
        serde_json::json!(["image/jpeg"])
    );
}
