//! Every output of the `ardet` commands, byte for byte, against digests recorded with the
//! binary of commit 13169ba — before issue 12 moved the session format, the experiment
//! harness, the detector families, the warp and the furniture catalogue into their own places.
//! A refactoring changes where code lives, never what it writes: any digest that moves here
//! is a behaviour change and must be explained, not re-recorded. Issue 11's object stage is
//! digested apart (`…#objects`: the `"objects"` key of `results.json`, the objects table of
//! `ablation`), so the paper's outputs are still checked against the old digests.
//!
//! The commands cover every writer: `synth` (built-in furniture with RGB, depth and simulated
//! detections; textured assets; a phone trajectory), `synth overlay`, `synth furniture`,
//! `ablation` (replayed detections, depth geometry, every size estimator), `sweep`, `eval`,
//! `replay`, `detect` (a real ONNX model on a photo), `import realdata` and `study sizes`.
//! (`ablation` on the built-in default is pinned by `ablation_main_job.rs`.)
//!
//! `ARDET_RECORD_DIGESTS=1 cargo test -p ardet-tests --test outputs_unchanged` rewrites
//! `tests/digests/outputs.txt` from the binary under test; `ARDET_BINARY=/path/to/ardet` runs
//! another build (how the digests were recorded: the binary of 13169ba, built from a clone).

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use ardet_tests::{Rng, WORKSPACE, ardet_binary};

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn shared(path: &str) -> PathBuf {
    Path::new(WORKSPACE).join("../shared").join(path)
}

/// Runs `ardet args…` in `cwd` and returns its standard output.
fn run(cwd: &Path, args: &[OsString]) -> Vec<u8> {
    let output = Command::new(ardet_binary())
        .current_dir(cwd)
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .expect("ardet starts");
    assert!(
        output.status.success(),
        "ardet {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

fn args(list: &[&str]) -> Vec<OsString> {
    list.iter().map(OsString::from).collect()
}

/// Every file under `dir` (marker files of committed output folders left out), by path
/// relative to `root`.
fn collect(root: &Path, dir: &Path, out: &mut BTreeMap<String, u64>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("readable dir")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(root, &path, out);
        } else if path.file_name().is_some_and(|n| n != ".ardet-output") {
            let name = path.strip_prefix(root).expect("inside").to_string_lossy();
            let bytes = std::fs::read(&path).expect("file");
            if path.file_name().is_some_and(|n| n == "results.json") {
                // The paper's report as before issue 11, and the object stage's key apart.
                let (before, objects) = ardet_tests::split_objects_key(&bytes);
                out.insert(name.clone().into_owned(), fnv1a(&before));
                if !objects.is_empty() {
                    out.insert(format!("{name}#objects"), fnv1a(&objects));
                }
            } else {
                out.insert(name.into_owned(), fnv1a(&bytes));
            }
        }
    }
}

/// A replay stream of 40 frames, 3 detections each, fixed by its seed.
fn replay_stream() -> String {
    let mut rng = Rng(12);
    let labels = ["chair", "couch", "tv", "bottle", "dining table"];
    let mut text = String::new();
    for _ in 0..40 {
        let c = [
            rng.range(-1.0, 1.0),
            rng.range(1.2, 1.6),
            rng.range(-1.0, 1.0),
        ];
        let dets: Vec<String> = (0..3)
            .map(|_| {
                let label = labels[rng.below(labels.len())];
                let loc = [
                    rng.range(-3.0, 3.0),
                    rng.range(0.0, 1.5),
                    rng.range(-3.0, 3.0),
                ];
                let size = [rng.range(0.05, 2.0), rng.range(0.05, 2.0)];
                format!(
                    r#"{{"label":"{label}","p":{},"loc":[{},{},{}],"size":[{},{}]}}"#,
                    rng.range(0.1, 0.95),
                    loc[0],
                    loc[1],
                    loc[2],
                    size[0],
                    size[1]
                )
            })
            .collect();
        writeln!(
            text,
            r#"{{"camera_center":[{},{},{}],"detections":[{}]}}"#,
            c[0],
            c[1],
            c[2],
            dets.join(",")
        )
        .expect("string");
    }
    text
}

/// Whether a line reports a wall-clock time (`… in 0.1 s …`, `total 0.1 s`): a number followed
/// by the word `s`.
fn mentions_seconds(line: &str) -> bool {
    let words: Vec<&str> = line.split_whitespace().collect();
    words
        .windows(2)
        .any(|w| w[0].parse::<f64>().is_ok() && w[1].trim_end_matches([',', ')', ';']) == "s")
}

/// `detect`'s JSON line with every fractional number rounded to 3 decimals: ONNX Runtime picks
/// its kernels by CPU (AVX2 or AVX-512), so a score's last bits differ from machine to
/// machine; the overlay PNG it writes (boxes on whole pixels) is digested as it is.
fn round_scores(line: &str) -> String {
    fn round(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => {
                let x = n.as_f64().unwrap_or(f64::NAN);
                *v = serde_json::json!(format!("{x:.3}"));
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(round),
            serde_json::Value::Object(o) => o.values_mut().for_each(round),
            _ => {}
        }
    }
    match serde_json::from_str::<serde_json::Value>(line) {
        Ok(mut v) => {
            round(&mut v);
            v.to_string()
        }
        Err(_) => line.to_owned(),
    }
}

/// Runs every command and returns the digest of every file it wrote and of its standard
/// output (`<command>.stdout`).
fn digests() -> BTreeMap<String, u64> {
    let dir = tempfile::tempdir().expect("tempdir");
    let cwd = dir.path();
    // Inputs by a relative path through a link, so that outputs that name an input (detect's
    // lines, ATTRIBUTION.txt) do not depend on where the checkout lies.
    let target = std::fs::canonicalize(shared("")).expect("../shared beside the workspace");
    std::os::unix::fs::symlink(&target, cwd.join("shared")).expect("link ../shared");
    let assets = PathBuf::from("shared/assets");
    let model = PathBuf::from("shared/models/yolox_nano_416.onnx");
    let photo = PathBuf::from("shared/images/jetson-inference_room_0.jpg");
    let realdata = PathBuf::from("shared/realdata");
    let trajectory = PathBuf::from("shared/trajectories/ARCore_sensor_pose.txt");
    let p = |p: &Path| p.to_str().expect("UTF-8 path").to_owned();
    std::fs::write(cwd.join("stream.jsonl"), replay_stream()).expect("write stream");

    let small = ["--frames", "4", "--width", "160", "--height", "120"];
    let commands: Vec<(&str, Vec<OsString>)> = vec![
        ("synth", {
            let mut a = args(&["synth", "--rooms", "2", "--seed", "3"]);
            a.extend(args(&small));
            a.extend(args(&["--images", "--detections", "--depth", "--out", "s"]));
            a
        }),
        ("synth_assets", {
            let mut a = args(&["synth", "--rooms", "1", "--images", "--assets"]);
            a.push(p(&assets).into());
            a.extend(args(&small));
            a.extend(args(&["--out", "sa"]));
            a
        }),
        ("synth_motion", {
            let mut a = args(&["synth", "--rooms", "1", "--motion"]);
            a.push(p(&trajectory).into());
            a.extend(args(&small));
            a.extend(args(&["--out", "sm"]));
            a
        }),
        (
            "overlay_upright",
            args(&[
                "synth",
                "overlay",
                "--session",
                "s/room_00",
                "--view",
                "upright",
                "--out",
                "ovu",
            ]),
        ),
        (
            "overlay_original",
            args(&[
                "synth",
                "overlay",
                "--session",
                "sa/room_00",
                "--out",
                "ovo",
            ]),
        ),
        ("furniture", args(&["synth", "furniture", "--out", "fu"])),
        (
            "ablation_recorded",
            args(&[
                "ablation",
                "--from",
                "s",
                "--detector",
                "recorded",
                "--geometry",
                "depth",
                "--size-estimator",
                "all",
                "--out",
                "ab",
            ]),
        ),
        (
            "ablation_sim",
            args(&["ablation", "--from", "sa", "--out", "abs"]),
        ),
        (
            "sweep",
            args(&[
                "sweep",
                "--param",
                "depth-noise",
                "--values",
                "0,0.05",
                "--sessions",
                "1",
                "--frames",
                "4",
                "--size",
                "160x120",
                "--out",
                "sw",
            ]),
        ),
        (
            "eval",
            args(&[
                "eval",
                "--gt",
                "ab/results/gt_upright.json",
                "--dt",
                "ab/results/all_gravity.json",
                "--json",
            ]),
        ),
        ("replay", args(&["replay", "stream.jsonl"])),
        ("detect", {
            let mut a = args(&["detect", "--model"]);
            a.push(p(&model).into());
            a.push(p(&photo).into());
            a.extend(args(&["--gravity", "1,0,0", "--out", "de", "--json"]));
            a
        }),
        ("import", {
            let mut a = args(&["import", "realdata"]);
            a.push(p(&realdata).into());
            a.extend(args(&["--out", "re", "--points", "300"]));
            a
        }),
        ("study", args(&["study", "sizes", "--from", "re"])),
    ];
    let mut out = BTreeMap::new();
    for (name, a) in &commands {
        let stdout = run(cwd, a);
        // Lines with wall-clock times are not outputs.
        let kept: Vec<String> = std::str::from_utf8(&stdout)
            .expect("UTF-8 output")
            .lines()
            .filter(|l| !mentions_seconds(l))
            .map(|l| {
                if *name == "detect" {
                    round_scores(l)
                } else {
                    l.to_owned()
                }
            })
            .collect();
        let text = kept.join("\n");
        let (before, objects) = ardet_tests::split_objects_table(&text);
        out.insert(format!("{name}.stdout"), fnv1a(before.as_bytes()));
        if !objects.is_empty() {
            out.insert(format!("{name}.stdout#objects"), fnv1a(objects.as_bytes()));
        }
    }
    std::fs::remove_file(cwd.join("stream.jsonl")).expect("remove stream");
    std::fs::remove_file(cwd.join("shared")).expect("remove the link");
    collect(cwd, cwd, &mut out);
    out
}

#[test]
fn every_output_is_byte_identical_to_the_recorded_digests() {
    let path = Path::new(WORKSPACE).join("tests/digests/outputs.txt");
    let now = digests();
    let text: String = now
        .iter()
        .map(|(name, d)| format!("{d:016x} {name}\n"))
        .collect();
    if std::env::var_os("ARDET_RECORD_DIGESTS").is_some() {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("digests dir");
        std::fs::write(&path, &text).expect("write digests");
        return;
    }
    let recorded = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (the recorded digests)", path.display()));
    let recorded: BTreeMap<&str, &str> = recorded
        .lines()
        .map(|l| {
            let (d, name) = l.split_once(' ').expect("`digest name` lines");
            (name, d)
        })
        .collect();
    let mut problems = Vec::new();
    for (name, d) in &recorded {
        match now.get(*name) {
            None => problems.push(format!("{name}: no longer written")),
            Some(n) if format!("{n:016x}") != *d => problems.push(format!("{name}: changed")),
            Some(_) => {}
        }
    }
    for name in now.keys() {
        if !recorded.contains_key(name.as_str()) {
            problems.push(format!("{name}: new output"));
        }
    }
    assert!(
        problems.is_empty(),
        "{} of {} outputs differ from the recorded digests:\n{}",
        problems.len(),
        recorded.len(),
        problems.join("\n")
    );
    assert!(recorded.len() > 100, "suspiciously few outputs recorded");
}
