//! Issue 16: `save_to_path` truncated the file first, so a `kill -9` during a save lost the
//! previous good map (8 of 8 times on a 146 MB map). It writes a temporary file, fsyncs it
//! and renames it over the old one now: here a child process saving a large map is killed at
//! many moments, and after every kill the file on disk loads — as the old map or the new one,
//! never torn.
//!
//! The child is this test binary itself, re-run with `--ignored --exact` on the `#[ignore]`d
//! [`child_saves_until_killed`] and the map path in an environment variable.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ardet_core::{Category, Geometry, MapContext, MapObservation};
use ardet_map::OnlineSemanticMap;
use common::*;
use nalgebra::Point3;

const CHILD_ENV: &str = "ARDET_ATOMIC_SAVE_CHILD";
/// The line the child prints when its map is built and its saves begin.
const SAVING: &str = "ardet-atomic-save-child: saving";

/// A map of `n` superpoints, one per observation, 10 m apart (no two merge).
fn big_map(n: usize, label: usize) -> OnlineSemanticMap {
    let mut map = new_map(2.0);
    let mut p = Vec::new();
    for chunk in 0..n / 100 {
        let observations: Vec<MapObservation> = (0..100)
            .map(|j| {
                let i = chunk * 100 + j;
                let loc = Point3::new(
                    (i % 1000) as f64 * 10.0,
                    0.0,
                    (i / 1000) as f64 * 10.0 + 5.0,
                );
                MapObservation {
                    label: category(label),
                    p_l: 0.8,
                    geometry: Some(Geometry {
                        loc,
                        distance_m: 5.0,
                        size_m: [0.5, 0.5],
                        n_points: 10,
                    }),
                }
            })
            .collect();
        p.clear();
        map.observe_frame(
            &MapContext::new(chunk as u64, Point3::new(0.0, 0.0, 0.0)),
            &observations,
            &mut p,
        )
        .expect("observe");
    }
    map
}

fn label_of(map: &OnlineSemanticMap) -> Category {
    map.superpoint(0).expect("a superpoint").top_label
}

/// Not a test on its own: the child process of the kill test (it saves until killed).
#[test]
#[ignore = "child process of the kill test, run by it"]
fn child_saves_until_killed() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        panic!("run only by `a_kill_during_save_always_leaves_a_loadable_map`");
    };
    let map = big_map(60_000, 1);
    // The parent starts its kill timer at this line (building the map takes seconds in a debug
    // build on a loaded machine: a timer from the spawn could expire before the first save).
    println!("{SAVING}");
    loop {
        map.save_to_path(&path).expect("save");
    }
}

#[test]
fn a_kill_during_save_always_leaves_a_loadable_map() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("map.bin");
    let old = big_map(60_000, 0);
    old.save_to_path(&path).expect("first save");
    let size = std::fs::metadata(&path).expect("saved").len();
    assert!(
        size > 4_000_000,
        "the map should take a while to write ({size} bytes)"
    );
    let (old_label, new_label) = (label_of(&old), label_of(&big_map(100, 1)));
    let mut seen_new = false;
    let mut rng = SplitMix(7);
    let me = std::env::current_exe().expect("test binary");
    for kill in 0..25 {
        let mut child = Command::new(&me)
            .args([
                "--ignored",
                "--exact",
                "child_saves_until_killed",
                "--test-threads",
                "1",
                "--nocapture",
            ])
            .env(CHILD_ENV, &path)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("child starts");
        // The child spends a while building its map, then says so and saves in a loop: kill
        // it at a random moment of that loop.
        let stdout = child.stdout.take().expect("piped");
        let saving = BufReader::new(stdout)
            .lines()
            .map_while(Result::ok)
            // libtest's `test child_saves_until_killed ... ` precedes it on the same line.
            .any(|line| line.ends_with(SAVING));
        assert!(saving, "kill {kill}: the child ended before saving");
        let wait = Duration::from_millis(rng.below(1200) as u64);
        let started = Instant::now();
        while started.elapsed() < wait {
            std::thread::sleep(Duration::from_millis(10));
        }
        child.kill().expect("SIGKILL");
        child.wait().expect("reaped");
        let loaded = OnlineSemanticMap::load_from_path(&path)
            .unwrap_or_else(|e| panic!("kill {kill} after {wait:?}: the map on disk is lost: {e}"));
        let label = label_of(&loaded);
        assert!(
            label == old_label || label == new_label,
            "kill {kill}: {label:?}"
        );
        assert_eq!(loaded.len(), 60_000, "kill {kill}: a partial map");
        seen_new |= label == new_label;
    }
    // The kills did land during saves: at least one completed save replaced the old map.
    assert!(
        seen_new,
        "no save completed between kills; the test did not exercise saving"
    );
    // Temporary files of killed saves stay beside the map under their own dot-names, never
    // in its place.
    for entry in std::fs::read_dir(dir.path()).expect("ls") {
        let name = entry.expect("entry").file_name();
        let name = name.to_string_lossy();
        assert!(
            name == "map.bin" || name.starts_with(".map.bin.tmp-"),
            "{name}"
        );
    }
}
