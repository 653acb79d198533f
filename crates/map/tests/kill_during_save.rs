//! `save_to_path_with_sections` is atomic, proved by `SIGKILL`: a child process saves a ~61 MB
//! map file (40,000 superpoints and a 55 MiB extension section) to one path in a loop, and is
//! killed at five moments spread over a save, 10 % to 90 % of the way through. After every kill
//! the file at the path loads, equals the expected map and section, and is the last save that
//! completed (a small counter section says which) — never a torn, empty or half-renamed file.
//! A final save removes the temporaries the killed saves left behind (Linux). About 12–16 s in
//! a debug build on two busy cores.
//!
//! The child is this test binary itself, re-run with `--exact child_saves_until_killed
//! --nocapture` and the target path in [`CHILD_ENV`]; it prints `ardet-save: start <n>` before
//! and `ardet-save: done <n>` after each save, which the parent reads to time its kills.
//! Without the variable, that test does nothing.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use ardet_core::{Geometry, MapContext, MapObservation};
use ardet_map::{MapSection, OnlineSemanticMap};
use common::*;
use nalgebra::Point3;

const CHILD_ENV: &str = "ARDET_MAP_KILL_DURING_SAVE_TARGET";
/// Starts the child's announcements (the test harness may print its own text before them on
/// the same line).
const MARK: &str = "ardet-save: ";
const SUPERPOINTS: usize = 40_000;
const SECTION_BYTES: usize = 55 << 20;
const KILLS: usize = 5;
/// Any wait on the child longer than this is a failure, not a hang.
const PATIENCE: Duration = Duration::from_secs(60);

/// The map both processes build: `SUPERPOINTS` couches 10 m apart (none merge).
fn expected_map() -> OnlineSemanticMap {
    let mut map = new_map(2.0);
    let mut p = Vec::new();
    for chunk in 0..SUPERPOINTS / 200 {
        let observations: Vec<MapObservation> = (0..200)
            .map(|j| {
                let i = chunk * 200 + j;
                MapObservation {
                    label: category(1),
                    p_l: 0.8,
                    geometry: Some(Geometry {
                        loc: Point3::new(
                            (i % 200) as f64 * 10.0,
                            0.0,
                            (i / 200) as f64 * 10.0 + 5.0,
                        ),
                        distance_m: 5.0,
                        size_m: [1.0, 0.8],
                        n_points: 10,
                    }),
                }
            })
            .collect();
        p.clear();
        map.observe_frame(
            &MapContext::new(chunk as u64, Point3::origin()),
            &observations,
            &mut p,
        )
        .expect("observe");
    }
    map
}

/// The large section: a position-dependent pattern, so misplaced bytes would show.
fn expected_section() -> MapSection {
    let mut bytes = vec![0u8; SECTION_BYTES];
    for (i, word) in bytes.chunks_exact_mut(8).enumerate() {
        word.copy_from_slice(&(i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15).to_le_bytes());
    }
    MapSection::new(*b"BIGTEST1", bytes)
}

/// Which save wrote a file: the child's number (`kill`) and its save counter.
fn counter(kill: u64, save: u64) -> MapSection {
    let mut bytes = kill.to_le_bytes().to_vec();
    bytes.extend_from_slice(&save.to_le_bytes());
    MapSection::new(*b"COUNTER1", bytes)
}

/// The child: saves forever, announcing each save on stdout.
#[test]
fn child_saves_until_killed() {
    let Some(target) = std::env::var_os(CHILD_ENV) else {
        return; // only meaningful as the child of the kill test
    };
    let kill: u64 = std::env::var("ARDET_MAP_KILL_NUMBER")
        .expect("kill number")
        .parse()
        .expect("a number");
    let map = expected_map();
    let section = expected_section();
    for save in 0u64.. {
        let sections = [section.clone(), counter(kill, save)];
        println!("{MARK}start {save}");
        map.save_to_path_with_sections(&target, &sections)
            .expect("save");
        println!("{MARK}done {save}");
    }
}

/// The child's announcements (`start <n>`, `done <n>`), read on a thread so that the parent can
/// time out.
fn lines_of(child: &mut Child) -> Receiver<String> {
    let stdout = child.stdout.take().expect("piped stdout");
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            let Some((_, event)) = line.split_once(MARK) else {
                continue;
            };
            if tx.send(event.to_owned()).is_err() {
                break;
            }
        }
    });
    rx
}

/// Waits for the line `want`, returning when it came.
fn wait_for(rx: &Receiver<String>, child: &mut Child, want: &str) -> Instant {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) if line == want => return Instant::now(),
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                let status = child.wait();
                panic!("waiting for {want:?}: {e} (child: {status:?})");
            }
        }
    }
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".map.bin.tmp-"))
        .collect()
}

#[test]
fn a_killed_save_never_leaves_a_torn_file() {
    let started = Instant::now();
    let dir = tempfile::tempdir().expect("tempdir");
    let path: PathBuf = dir.path().join("map.bin");
    let (map, section) = (expected_map(), expected_section());
    let me = std::env::current_exe().expect("test binary");
    let mut save_duration = None;
    // The last save known to have completed (its "done" line was read).
    let mut last_done: Option<(u64, u64)> = None;
    let mut torn_saves = 0;
    for kill in 0..KILLS as u64 {
        let mut child = Command::new(&me)
            .args(["--exact", "child_saves_until_killed", "--nocapture"])
            .args(["--test-threads", "1"])
            .env(CHILD_ENV, &path)
            .env("ARDET_MAP_KILL_NUMBER", kill.to_string())
            .stdout(Stdio::piped())
            .spawn()
            .expect("child starts");
        let rx = lines_of(&mut child);
        // The first child completes one save, so that the file exists whole, and its length
        // times the kills; every child is then killed during a save.
        let mut save = 0;
        if save_duration.is_none() {
            let t0 = wait_for(&rx, &mut child, "start 0");
            let t1 = wait_for(&rx, &mut child, "done 0");
            save_duration = Some(t1 - t0);
            last_done = Some((kill, 0));
            save = 1;
        }
        let duration = save_duration.expect("timed");
        wait_for(&rx, &mut child, &format!("start {save}"));
        let at = duration.mul_f64((kill as f64 + 0.5) / KILLS as f64);
        std::thread::sleep(at);
        child.kill().expect("SIGKILL");
        child.wait().expect("reaped");
        // Lines the child printed before it died: saves may have completed meanwhile.
        let mut in_flight = save;
        while let Ok(line) = rx.try_recv() {
            if let Some(n) = line.strip_prefix("start ") {
                in_flight = n.parse().expect("a save number");
            } else if let Some(n) = line.strip_prefix("done ") {
                last_done = Some((kill, n.parse().expect("a save number")));
            }
        }
        let left = temporaries(dir.path())
            .iter()
            .any(|n| n.starts_with(&format!(".map.bin.tmp-{}-", child.id())));
        torn_saves += usize::from(left);

        let (loaded, sections) = OnlineSemanticMap::load_from_path_with_sections(&path)
            .unwrap_or_else(|e| panic!("kill {kill} at {at:?} of a {duration:?} save: {e}"));
        assert!(loaded == map, "kill {kill}: another map");
        assert_eq!(sections.len(), 2, "kill {kill}");
        assert!(
            sections[0] == section,
            "kill {kill}: the large section differs"
        );
        // The file is the last completed save, or the one in flight if its rename came
        // before the kill.
        let done = last_done.expect("a save completed");
        assert!(
            sections[1] == counter(done.0, done.1) || sections[1] == counter(kill, in_flight),
            "kill {kill}: file from save {:?}, last done {done:?}",
            sections[1].bytes
        );
        eprintln!(
            "kill {kill} at {at:?} of a {duration:?} save: {}",
            if left {
                "mid-save, previous file intact"
            } else {
                "after the rename"
            }
        );
    }
    assert!(
        torn_saves > 0,
        "no kill landed during a save: the test did not exercise atomicity"
    );
    // The next successful save removes the temporaries of the dead saves.
    map.save_to_path_with_sections(&path, &[section])
        .expect("final save");
    if cfg!(target_os = "linux") {
        assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    }
    eprintln!(
        "{torn_saves} of {KILLS} kills mid-save; {:?} in all",
        started.elapsed()
    );
}
