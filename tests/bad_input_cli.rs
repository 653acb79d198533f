//! Issue 16, "bad input never hangs, crashes or lies": one test per case the hostile-user
//! run found, each named after it, through the real binary. Every run has a deadline: a
//! regression to a hang fails here instead of stalling the suite. A panic (exit 101) or an
//! abort (a signal) never counts as a clear error.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const DEADLINE: Duration = Duration::from_secs(120);

/// Runs `ardet ARGS` with a deadline: (exit code, stdout, stderr). A hang or a signal fails.
fn ardet(args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(ardet_tests::ardet_binary())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the ardet binary runs");
    // Drain the pipes on threads so that a chatty child never blocks on a full pipe.
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let out_t = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if started.elapsed() > DEADLINE {
            child.kill().ok();
            child.wait().ok();
            panic!("ardet {args:?} hung (killed after {DEADLINE:?})");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (stdout, stderr) = (
        out_t.join().expect("stdout thread"),
        err_t.join().expect("stderr thread"),
    );
    let code = status
        .code()
        .unwrap_or_else(|| panic!("ardet {args:?} was killed by a signal (abort?):\n{stderr}"));
    assert_ne!(code, 101, "ardet {args:?} panicked:\n{stderr}");
    (code, stdout, stderr)
}

/// Asserts a clean failure whose message holds every needle.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let (code, _, stderr) = ardet(args);
    assert_ne!(code, 0, "ardet {args:?} succeeded on bad input:\n{stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "ardet {args:?}: the error lacks {needle:?}:\n{stderr}"
        );
    }
    stderr
}

fn ok(args: &[&str]) -> String {
    let (code, stdout, stderr) = ardet(args);
    assert_eq!(code, 0, "ardet {args:?} failed:\n{stderr}");
    stdout
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

/// One small synthetic session folder `DIR/room_00` (with detections.jsonl and, if asked,
/// images).
fn session(dir: &Path, images: bool) -> PathBuf {
    let out = dir.join("data");
    let mut args = vec![
        "synth",
        "--rooms",
        "1",
        "--frames",
        "4",
        "--width",
        "160",
        "--height",
        "120",
        "--detections",
        "--out",
        s(&out),
    ];
    if images {
        args.push("--images");
    }
    ok(&args);
    out.join("room_00")
}

fn read_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .expect("readable")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}

fn write_lines(path: &Path, lines: &[Value]) {
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(path, text).expect("writable");
}

fn edit_frames(room: &Path, edit: impl FnOnce(&mut Vec<Value>)) {
    let path = room.join("frames.jsonl");
    let mut lines = read_lines(&path);
    edit(&mut lines);
    write_lines(&path, &lines);
}

fn edit_json(path: &Path, edit: impl FnOnce(&mut Value)) {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("readable")).expect("JSON");
    edit(&mut v);
    std::fs::write(path, v.to_string()).expect("writable");
}

fn ablation_from(data: &Path, out: &Path) -> Vec<String> {
    [
        "ablation",
        "--from",
        s(data),
        "--detector",
        "recorded",
        "--out",
        s(out),
    ]
    .iter()
    .map(|a| a.to_string())
    .collect()
}

fn args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

const REPLAY_LINE: &str = r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.8,"loc":[1,0,2],"size":[0.7,0.9]}]}"#;

// ---- hangs -------------------------------------------------------------------------------

#[test]
fn replay_of_a_detection_1e29_m_away_is_refused_not_a_hang() {
    let dir = tempfile::tempdir().expect("tempdir");
    let stream = dir.path().join("far.jsonl");
    std::fs::write(
        &stream,
        r#"{"camera_center":[1e29,0,0],"detections":[{"label":"chair","p":0.8,"loc":[1e29,0,2],"size":[0.7,0.9]}]}"#,
    )
    .expect("write");
    refused(
        &["replay", s(&stream)],
        &[
            "line 1",
            "camera_center.x = 1e29 is out of range",
            "MAX_COORDINATE_M",
        ],
    );
    // The detection alone far away: named too.
    std::fs::write(
        &stream,
        r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.8,"loc":[1e29,0,2],"size":[0.7,0.9]}]}"#,
    )
    .expect("write");
    refused(&["replay", s(&stream)], &["detections[0].loc.x = 1e29"]);
}

#[test]
fn ablation_from_a_session_shifted_by_1e29_m_is_refused_not_a_hang() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    edit_frames(&room, |lines| {
        for f in lines {
            let t = &mut f["world_from_camera"]["translation_m"][0];
            *t = serde_json::json!(t.as_f64().expect("number") + 1e29);
            for p in f["points_in_world"].as_array_mut().expect("points") {
                p[0] = serde_json::json!(p[0].as_f64().expect("number") + 1e29);
            }
        }
    });
    let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
    refused(&args(&a), &["translation.x = 1e29 is out of range"]);
    assert!(
        !dir.path().join("out").exists(),
        "a failed command wrote --out"
    );
}

#[test]
fn replay_with_a_scale_db_bound_of_3e19_m_is_refused_not_a_hang() {
    replay_with_scale_db(
        "db.toml",
        "[[category]]\nname = \"chair\"\nwidth = [0.3, 3e19]\nheight = [0.4, 1.2]\n",
        &["db.toml", "width[1] must be <= 1e4 m", "3e19"],
    );
}

/// `ardet replay --scale-db NAME` (holding `text`) of one good line must fail with `needles`.
fn replay_with_scale_db(name: &str, text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join(name);
    std::fs::write(&db, text).expect("write");
    let stream = dir.path().join("s.jsonl");
    std::fs::write(&stream, REPLAY_LINE).expect("write");
    refused(&["replay", "--scale-db", s(&db), s(&stream)], needles);
}

#[test]
fn synth_motion_whose_3x3_block_is_not_a_rotation_is_refused_not_a_hang() {
    let dir = tempfile::tempdir().expect("tempdir");
    let motion = dir.path().join("motion.txt");
    let mut text = String::from("# t r00 r01 r02 tx r10 r11 r12 ty r20 r21 r22 tz\n");
    for i in 0..50u64 {
        // A scaled identity and a shear: neither is a rotation.
        let m = if i % 2 == 0 {
            "2 0 0 0 0 2 0 0 0 0 2 0"
        } else {
            "1 5 0 0 0 1 0 0 0 0 1 0"
        };
        text += &format!("{} {m}\n", i * 100_000_000);
    }
    std::fs::write(&motion, text).expect("write");
    synth_with_motion_is_refused(&motion, &["motion.txt:2", "not a rotation"]);
}

/// `ardet synth --motion MOTION` must fail with `needles` and write no `--out`.
fn synth_with_motion_is_refused(motion: &Path, needles: &[&str]) {
    let out = motion.with_file_name("out");
    refused(
        &[
            "synth",
            "--rooms",
            "1",
            "--frames",
            "3",
            "--motion",
            s(motion),
            "--out",
            s(&out),
        ],
        needles,
    );
    assert!(!out.exists(), "a failed synth wrote --out");
}

#[test]
fn detect_threads_1000_is_refused() {
    refused(
        &["detect", "--model", "x.onnx", "x.png", "--threads", "1000"],
        &["--threads", "1..=256"],
    );
}

// ---- panics and aborts ---------------------------------------------------------------------

#[test]
fn synth_motion_with_poses_1e29_2e26_and_1e21_ns_apart_is_refused_not_a_panic() {
    let dir = tempfile::tempdir().expect("tempdir");
    for dt in ["1e29", "2e26", "1e21"] {
        let motion = dir.path().join(format!("motion_{dt}.txt"));
        let t = dt.parse::<f64>().expect("number");
        std::fs::write(
            &motion,
            format!("0 1 0 0 0 0 1 0 0 0 0 1 0\n{t:.0} 1 0 0 1 0 1 0 0 0 0 1 0\n"),
        )
        .expect("write");
        synth_with_motion_is_refused(&motion, &["time span of the poses", "MAX_DURATION_S"]);
    }
}

#[test]
fn detect_with_a_model_declaring_a_100000x100000_input_is_refused_before_allocating() {
    let model = Path::new(ardet_tests::WORKSPACE).join("fixtures/onnx/tiny_huge_input.onnx");
    assert!(model.is_file(), "fixture {} missing", model.display());
    let dir = tempfile::tempdir().expect("tempdir");
    let photo = dir.path().join("grey.png");
    image::RgbImage::from_pixel(64, 32, image::Rgb([90, 90, 90]))
        .save(&photo)
        .expect("png");
    refused(
        &["detect", "--model", s(&model), s(&photo)],
        &[
            "tiny_huge_input.onnx",
            "input.width = 100000 is out of range",
        ],
    );
}

#[test]
fn overlay_of_a_session_with_100000x100000_intrinsics_is_refused_before_allocating() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), true);
    edit_json(&room.join("session.json"), |v| {
        let k = &mut v["intrinsics"];
        for (f, x) in [
            ("width", 100_000),
            ("height", 100_000),
            ("cx", 50_000),
            ("cy", 50_000),
        ] {
            k[f] = serde_json::json!(x);
        }
    });
    let out = dir.path().join("overlays");
    refused(
        &[
            "synth",
            "overlay",
            "--session",
            s(&room),
            "--view",
            "upright",
            "--out",
            s(&out),
        ],
        &["session.json", "intrinsics.width = 100000 is out of range"],
    );
}

// ---- exit 0 on bad data --------------------------------------------------------------------

#[test]
fn ablation_from_a_session_with_swapped_frame_indices_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    edit_frames(&room, |lines| {
        let (a, b) = (lines[0]["index"].clone(), lines[1]["index"].clone());
        lines[0]["index"] = b;
        lines[1]["index"] = a;
    });
    let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
    refused(
        &args(&a),
        &["frames.jsonl:2", "index", "unique and increasing"],
    );
}

#[test]
fn ablation_from_a_session_with_a_duplicate_frame_index_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    edit_frames(&room, |lines| lines[2]["index"] = lines[1]["index"].clone());
    let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
    refused(&args(&a), &["frames.jsonl:3", "1 after 1"]);
}

#[test]
fn detect_gravity_1e308_1e308_0_is_the_45_degree_roll_not_upright() {
    let model = Path::new(ardet_tests::WORKSPACE).join("fixtures/onnx/tiny_yolox.onnx");
    let dir = tempfile::tempdir().expect("tempdir");
    let photo = dir.path().join("grey.png");
    image::RgbImage::from_pixel(64, 32, image::Rgb([90, 90, 90]))
        .save(&photo)
        .expect("png");
    let huge = ok(&[
        "detect",
        "--model",
        s(&model),
        s(&photo),
        "--gravity",
        "1e308,1e308,0",
    ]);
    let unit = ok(&[
        "detect",
        "--model",
        s(&model),
        s(&photo),
        "--gravity",
        "1,1,0",
    ]);
    assert!(huge.contains("roll 45.0 deg"), "{huge}");
    // Same direction, same answer, whatever the magnitude.
    assert_eq!(
        huge.lines().skip(1).collect::<Vec<_>>(),
        unit.lines().skip(1).collect::<Vec<_>>()
    );
}

#[test]
fn ablation_from_a_session_whose_gt_category_id_is_2pow32_plus_62_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    edit_json(&room.join("gt_original.json"), |v| {
        v["annotations"][0]["category_id"] = serde_json::json!((1u64 << 32) + 62);
    });
    let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
    refused(
        &args(&a),
        &["gt_original.json", "annotations[0].category_id"],
    );
}

#[test]
fn ablation_from_a_session_whose_gt_width_or_object_id_wraps_32_bits_is_refused() {
    for (edit, needle) in [
        ("width", "images[0].width"),
        ("object_id", "annotations[0].ardet.object_id"),
    ] {
        let dir = tempfile::tempdir().expect("tempdir");
        let room = session(dir.path(), false);
        edit_json(&room.join("gt_original.json"), |v| {
            let huge = serde_json::json!((1u64 << 32) + 160);
            match edit {
                "width" => v["images"][0]["width"] = huge,
                _ => v["annotations"][0]["ardet"]["object_id"] = huge,
            }
        });
        let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
        refused(&args(&a), &["gt_original.json", needle]);
    }
}

#[test]
fn ablation_from_a_session_whose_gt_area_is_negative_is_refused_as_ardet_eval_does() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    edit_json(&room.join("gt_original.json"), |v| {
        v["annotations"][0]["area"] = serde_json::json!(-5);
    });
    let a = ablation_from(&dir.path().join("data"), &dir.path().join("out"));
    let session_err = refused(&args(&a), &["annotations[0].area", "negative area -5"]);
    // `ardet eval` says the same of the same file.
    let gt = room.join("gt_original.json");
    let dt = dir.path().join("dt.json");
    std::fs::write(&dt, "[]").expect("write");
    let eval_err = refused(
        &["eval", "--gt", s(&gt), "--dt", s(&dt)],
        &["negative area -5"],
    );
    assert!(
        session_err.contains("annotations[0].area") && eval_err.contains("annotations[0].area")
    );
}

#[test]
fn overlay_of_a_session_whose_image_path_leaves_the_folder_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), true);
    std::fs::create_dir_all(dir.path().join("data/other")).expect("mkdir");
    std::fs::copy(
        room.join("images/000000.png"),
        dir.path().join("data/other/x.png"),
    )
    .expect("copy");
    edit_frames(&room, |lines| {
        lines[0]["image"] = serde_json::json!("../other/x.png")
    });
    let out = dir.path().join("overlays");
    refused(
        &["synth", "overlay", "--session", s(&room), "--out", s(&out)],
        &["frames.jsonl:1", "image", "inside the session folder"],
    );
}

// ---- memory amplification ------------------------------------------------------------------

#[test]
fn a_2_6_mb_scale_db_is_refused_before_it_is_parsed() {
    let entry = "[[category]]\nname = \"chair\"\nwidth = [0.3, 1.0]\nheight = [0.4, 1.2]\n";
    replay_with_scale_db(
        "big.toml",
        &entry.repeat(40_000),
        &["big.toml", "2680000 bytes", "1048576"],
    );
}

#[test]
fn a_replay_line_of_50_mb_is_refused_without_buffering_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let stream = dir.path().join("long.jsonl");
    let det = r#"{"label":"chair","p":0.8,"loc":[1,0,2],"size":[0.7,0.9]},"#;
    let mut line = String::from(r#"{"camera_center":[0,0,0],"detections":["#);
    while line.len() < 50 << 20 {
        line.push_str(det);
    }
    line.push_str(r#"{"label":"chair","p":0.8,"loc":null,"size":null}]}"#);
    std::fs::write(&stream, format!("{REPLAY_LINE}\n{line}\n")).expect("write");
    refused(
        &["replay", s(&stream)],
        &["line 2", "longer than 16777216 bytes"],
    );
    // A line within the limit but with more detections than any detector emits.
    let many = format!(
        r#"{{"camera_center":[0,0,0],"detections":[{}{{"label":"chair","p":0.8,"loc":null,"size":null}}]}}"#,
        det.repeat(10_000)
    );
    std::fs::write(&stream, many).expect("write");
    refused(
        &["replay", s(&stream)],
        &["10001 in one frame", "MAX_DETECTIONS_PER_FRAME"],
    );
}

// ---- half-written or stale output ----------------------------------------------------------

#[test]
fn synth_into_an_existing_output_leaves_no_stale_detections_jsonl() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    assert!(room.join("detections.jsonl").exists());
    let out = dir.path().join("data");
    ok(&[
        "synth",
        "--rooms",
        "1",
        "--frames",
        "4",
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        s(&out),
    ]);
    assert!(
        !room.join("detections.jsonl").exists(),
        "the old detections.jsonl survived beside the new frames"
    );
    let a = ablation_from(&out, &dir.path().join("ab"));
    refused(&args(&a), &["detections.jsonl"]);
}

#[test]
fn an_output_folder_ardet_did_not_write_is_refused_without_force() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("mine");
    std::fs::create_dir(&out).expect("mkdir");
    std::fs::write(out.join("notes.txt"), "precious").expect("write");
    let synth = |extra: &[&str]| {
        let mut a = vec![
            "synth",
            "--rooms",
            "1",
            "--frames",
            "3",
            "--width",
            "160",
            "--height",
            "120",
            "--out",
            s(&out),
        ];
        a.extend_from_slice(extra);
        ardet(&a)
    };
    let (code, _, stderr) = synth(&[]);
    assert_ne!(code, 0);
    assert!(
        stderr.contains("--force") && stderr.contains(".ardet-output"),
        "{stderr}"
    );
    assert!(
        out.join("notes.txt").exists(),
        "a refused command touched the folder"
    );
    let (code, _, stderr) = synth(&["--force"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(out.join("room_00/session.json").exists() && !out.join("notes.txt").exists());
}

#[test]
fn an_output_folder_that_holds_an_input_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let room = session(dir.path(), false);
    let data = dir.path().join("data");
    let a = ablation_from(&data, &data);
    refused(&args(&a), &["would replace the input"]);
    assert!(room.join("frames.jsonl").exists(), "the sessions are gone");
}

/// `old` and `new` write different outputs to `out`. With `old`'s output in place, `new` is
/// killed at `n` moments spread over one uninterrupted run of it; after each kill `out` must
/// hold exactly `old`'s output or exactly `new`'s (a kill after the commit) — never a mix,
/// never nothing. Writing in place fails this (checked by disabling the staging folder).
fn killed_runs_leave_a_whole_output(old: &[&str], new: &[&str], out: &Path, n: usize) {
    ok(new);
    let new_tree = ardet_tests::output_files(out);
    let started = Instant::now();
    ok(new);
    let full = started.elapsed();
    ok(old);
    let old_tree = ardet_tests::output_files(out);
    assert!(!old_tree.is_empty() && old_tree != new_tree);
    for k in 0..n {
        // 5 % .. 100 % of the run, the commit at the very end included.
        let at = full.mul_f64(0.05 + 0.95 * k as f64 / (n - 1).max(1) as f64);
        let mut child = Command::new(ardet_tests::ardet_binary())
            .args(new)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn");
        std::thread::sleep(at);
        child.kill().ok(); // SIGKILL
        child.wait().ok();
        let after = ardet_tests::output_files(out);
        if after == new_tree {
            ok(old); // the kill came after the commit: put the old output back
        } else {
            assert!(
                after == old_tree,
                "kill {k} at {at:?} of {full:?}: --out is neither the old nor the new output \
                 ({} files; old {}, new {})",
                after.len(),
                old_tree.len(),
                new_tree.len()
            );
        }
    }
}

#[test]
fn synth_killed_at_any_moment_leaves_the_previous_output_whole() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("data");
    let run = |seed: &'static str| {
        [
            "synth",
            "--rooms",
            "3",
            "--frames",
            "6",
            "--width",
            "160",
            "--height",
            "120",
            "--images",
            "--detections",
            "--seed",
            seed,
            "--out",
        ]
    };
    let (mut old, mut new) = (run("0").to_vec(), run("1").to_vec());
    old.push(s(&out));
    new.push(s(&out));
    killed_runs_leave_a_whole_output(&old, &new, &out, 10);
}

#[test]
fn ablation_killed_at_any_moment_leaves_the_previous_output_whole() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("ab");
    let run = |seed: &'static str| {
        [
            "ablation",
            "--sessions",
            "2",
            "--frames",
            "6",
            "--size",
            "160x120",
            "--seed",
            seed,
            "--out",
        ]
    };
    let (mut old, mut new) = (run("0").to_vec(), run("1").to_vec());
    old.push(s(&out));
    new.push(s(&out));
    killed_runs_leave_a_whole_output(&old, &new, &out, 10);
}
