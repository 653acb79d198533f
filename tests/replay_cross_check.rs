//! `ardet replay` agrees with an independent Python implementation of spec §5.2's size test
//! and §5.3's semantic map (`reference/semantic_map_reference.py`, plain Python written from
//! the spec's text) on seeded random streams: every factor to 1e-9.
//!
//! The streams cluster locations so superpoints merge, mix labels (by COCO name and by id),
//! drop `loc` or `size`, come close to the camera (`d < 1 m`, negative scales), repeat exact
//! views and tie scores within a frame.
//!
//! The binary is built with `cargo build -p ardet-cli` and found through cargo's JSON artifact
//! messages (so any target dir works). The interpreter is `$ARDET_PYTHON`, else
//! `<workspace>/.venv/bin/python`, else `python3`; when none starts the test fails.

use std::path::Path;
use std::process::Command;

use ardet_tests::{Rng, WORKSPACE, ardet_binary, python};
use serde_json::Value;

const STREAMS: u64 = 24;
const TOLERANCE: f64 = 1e-9;

/// The database both implementations read: entries by name and by id, a spread of radii.
const SCALE_DB: &str = r#"
[[category]]
name = "chair"
width = [0.35, 1.0]
height = [0.6, 1.3]

[[category]]
id = 63 # couch
width = [0.8, 2.5]
height = [0.6, 1.2]

[[category]]
name = "cup"
width = [0.05, 0.2]
height = [0.06, 0.2]

[[category]]
name = "dining table"
width = [0.6, 2.5]
height = [0.6, 0.9]

[[category]]
id = 72 # tv
width = [0.3, 2.0]
height = [0.2, 1.2]
"#;

/// Labels as the stream writes them: names and COCO ids.
const LABELS: [&str; 7] = [
    "\"chair\"",
    "62",
    "\"couch\"",
    "\"cup\"",
    "\"dining table\"",
    "67",
    "72",
];

fn number(x: f64) -> String {
    // `{:?}` prints the shortest representation that parses back to the same f64.
    format!("{x:?}")
}

fn triple(v: [f64; 3]) -> String {
    format!("[{},{},{}]", number(v[0]), number(v[1]), number(v[2]))
}

/// One random stream as JSON lines.
fn stream(seed: u64) -> String {
    let mut rng = Rng(seed);
    let n_clusters = 2 + rng.below(5);
    let clusters: Vec<[f64; 3]> = (0..n_clusters)
        .map(|_| {
            [
                rng.range(-3.0, 3.0),
                rng.range(-1.0, 1.0),
                rng.range(-3.0, 3.0),
            ]
        })
        .collect();
    // A few fixed cameras so exact views repeat.
    let cameras: Vec<[f64; 3]> = (0..3)
        .map(|_| {
            [
                rng.range(-4.0, 4.0),
                rng.range(1.2, 1.7),
                rng.range(-4.0, 4.0),
            ]
        })
        .collect();
    let spread = [0.05, 0.3, 0.8][rng.below(3)];
    let n_frames = 20 + rng.below(60);
    let mut out = String::new();
    for f in 0..n_frames {
        let near = rng.chance(0.15);
        let cluster = clusters[rng.below(n_clusters)];
        let camera = if near {
            // Within a metre of a cluster: d < 1 m, negative scales.
            [
                cluster[0] + rng.range(-0.8, 0.8),
                cluster[1] + rng.range(-0.5, 0.5),
                cluster[2] + rng.range(-0.8, 0.8),
            ]
        } else if rng.chance(0.5) {
            cameras[rng.below(cameras.len())]
        } else {
            let t = f as f64 * 0.2;
            [4.0 * t.cos(), 1.5, 4.0 * t.sin()]
        };
        let n = rng.below(9);
        let tie = rng.range(0.3, 0.9);
        let mut dets = Vec::new();
        // Reused locations repeat views exactly from a fixed camera.
        let mut last_loc: Option<[f64; 3]> = None;
        for _ in 0..n {
            let label = LABELS[rng.below(LABELS.len())];
            let p = if rng.chance(0.3) { tie } else { rng.unit() };
            let c = clusters[rng.below(n_clusters)];
            let loc = match last_loc {
                Some(l) if rng.chance(0.2) => l,
                _ => [
                    c[0] + rng.range(-spread, spread),
                    c[1] + rng.range(-spread, spread),
                    c[2] + rng.range(-spread, spread),
                ],
            };
            last_loc = Some(loc);
            let loc_json = if rng.chance(0.1) {
                "null".to_owned()
            } else {
                triple(loc)
            };
            let size_json = if rng.chance(0.1) {
                "null".to_owned()
            } else {
                format!(
                    "[{},{}]",
                    number(rng.range(0.0, 2.5)),
                    number(rng.range(0.0, 1.6))
                )
            };
            let mut det = format!("{{\"label\":{label},\"p\":{}", number(p));
            // Sometimes omit a null field altogether.
            if loc_json != "null" || rng.chance(0.5) {
                det.push_str(&format!(",\"loc\":{loc_json}"));
            }
            det.push_str(&format!(",\"size\":{size_json}}}"));
            dets.push(det);
        }
        out.push_str(&format!(
            "{{\"camera_center\":{},\"detections\":[{}]}}\n",
            triple(camera),
            dets.join(",")
        ));
    }
    out
}

/// Builds `ardet` and returns the executable's path.
fn run(program: &Path, args: &[&Path]) -> Vec<Value> {
    let output = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", program.display()));
    assert!(
        output.status.success(),
        "{} failed:\n{}",
        program.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout)
        .expect("UTF-8 output")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad line {l:?}: {e}")))
        .collect()
}

#[test]
fn replay_equals_the_python_reference_on_random_streams() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("scale_db.toml");
    std::fs::write(&db, SCALE_DB).unwrap();
    let ardet = ardet_binary();
    let python = python();
    let script = Path::new(WORKSPACE).join("tests/reference/semantic_map_reference.py");
    let scale_db_flag = Path::new("--scale-db");
    let replay = Path::new("replay");

    let (mut n_lines, mut merged, mut contested, mut half) = (0, 0, 0, 0);
    for seed in 0..STREAMS {
        let path = dir.path().join(format!("stream_{seed}.jsonl"));
        std::fs::write(&path, stream(seed)).unwrap();
        let ours = run(&ardet, &[replay, scale_db_flag, &db, &path]);
        let theirs = run(&python, &[&script, scale_db_flag, &db, &path]);
        assert_eq!(ours.len(), theirs.len(), "seed {seed}: line counts");
        if seed == 0 {
            // `-` reads standard input, with the same result.
            let output = Command::new(&ardet)
                .args([replay, scale_db_flag, &db, Path::new("-")])
                .stdin(std::fs::File::open(&path).unwrap())
                .output()
                .unwrap();
            assert!(output.status.success());
            let piped: Vec<Value> = String::from_utf8(output.stdout)
                .unwrap()
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect();
            assert_eq!(piped, ours);
        }
        assert!(!ours.is_empty(), "seed {seed}: empty stream");
        for (a, b) in ours.iter().zip(&theirs) {
            for key in ["frame", "det", "label"] {
                assert_eq!(a[key], b[key], "seed {seed}: {key} in {a} vs {b}");
            }
            for key in ["p_l", "p_scale", "p_map", "p"] {
                let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
                assert!(
                    (x - y).abs() <= TOLERANCE,
                    "seed {seed}: {key} {x} vs {y}\n{a}\n{b}"
                );
            }
            let p_map = a["p_map"].as_f64().unwrap();
            merged += usize::from(p_map > 0.9);
            // p_scale = 0.5 implies geometry: p_map = 0.5 then comes from the map (E_l < E_o).
            contested += usize::from(p_map == 0.5 && a["p_scale"] == 0.5);
            half += usize::from(p_map == 0.5);
            n_lines += 1;
        }
    }
    // The streams exercise what they are meant to: merging with rewards, other labels winning
    // over detections with geometry, the no-geometry bypass.
    eprintln!("{n_lines} detections: {merged} p_map > 0.9, {contested} contested, {half} at 0.5");
    assert!(n_lines > 1000, "{n_lines} detections");
    assert!(merged > 50, "{merged} detections with p_map > 0.9");
    assert!(
        contested > 10,
        "{contested} detections with geometry and p_map = 0.5"
    );
    assert!(half > contested + 50, "{half} detections with p_map = 0.5");
}
