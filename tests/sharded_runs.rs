//! Sharding and seeds: `ardet ablation --shard K/N` (and `ardet sweep --shard K/N`) run as
//! independent jobs, and `ardet merge` of their folders writes exactly the bytes of the
//! unsharded run, in whatever order the folders are given; a merge of shards of different
//! runs, or with a shard missing, is refused. `--seeds N` reports each seed exactly as a
//! single run of that seed, plus the spread.

use std::path::Path;
use std::process::Command;

use ardet_tests::ardet_binary;

fn run(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let output = Command::new(ardet_binary())
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("ardet starts");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

fn ok(cwd: &Path, args: &[&str]) -> String {
    let (success, stdout, stderr) = run(cwd, args);
    assert!(success, "ardet {args:?} failed:\n{stderr}");
    stdout
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (ardet_tests::output_files(a), ardet_tests::output_files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for (name, bytes) in &fa {
        assert!(bytes == &fb[name], "{name} differs");
    }
}

const SMALL: [&str; 6] = ["--sessions", "4", "--frames", "5", "--size", "160x120"];

#[test]
fn three_shards_merged_are_the_unsharded_ablation_byte_for_byte() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cwd = dir.path();
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["ablation"];
        a.extend(SMALL);
        a.extend(extra);
        a
    };
    let whole = ok(cwd, &with(&["--out", "whole"]));
    for (k, out) in [("1/3", "s1"), ("2/3", "s2"), ("3/3", "s3")] {
        let text = ok(cwd, &with(&["--shard", k, "--out", out]));
        assert!(text.contains(&format!("shard {k}")), "{text}");
        assert!(cwd.join(out).join("partial.json").exists());
        assert!(!cwd.join(out).join("results.json").exists());
    }
    // Any order of the folders.
    let merged = ok(cwd, &["merge", "s3", "s1", "s2", "--out", "merged"]);
    assert_eq!(merged, whole, "printed tables differ");
    assert_same_files(&cwd.join("whole"), &cwd.join("merged"));

    // A missing shard, a shard given twice, and shards of another run are refused.
    let (success, _, e) = run(cwd, &["merge", "s1", "s2", "--out", "bad"]);
    assert!(!success && e.contains("2 of 3 shards"), "{e}");
    let (success, _, e) = run(cwd, &["merge", "s1", "s1", "s2", "--out", "bad"]);
    assert!(!success && e.contains("once each"), "{e}");
    ok(
        cwd,
        &[
            "ablation",
            "--sessions",
            "4",
            "--frames",
            "5",
            "--size",
            "160x120",
            "--seed",
            "9",
            "--shard",
            "2/3",
            "--out",
            "other",
        ],
    );
    let (success, _, e) = run(cwd, &["merge", "s1", "other", "s3", "--out", "bad"]);
    assert!(!success && e.contains("another run"), "{e}");
    assert!(
        !cwd.join("bad").exists(),
        "a failed merge left output behind"
    );
}

#[test]
fn two_shards_of_a_sweep_merge_into_the_unsharded_sweep() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cwd = dir.path();
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["sweep", "--param", "gravity-noise", "--values", "0,2"];
        a.extend(SMALL);
        a.extend(extra);
        a
    };
    let whole = ok(cwd, &with(&["--out", "whole"]));
    ok(cwd, &with(&["--shard", "1/2", "--out", "a"]));
    ok(cwd, &with(&["--shard", "2/2", "--out", "b"]));
    let merged = ok(cwd, &["merge", "b", "a", "--out", "merged"]);
    assert_eq!(merged, whole);
    assert_same_files(&cwd.join("whole"), &cwd.join("merged"));
}

#[test]
fn each_seed_of_a_multi_seed_run_is_that_seeds_single_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cwd = dir.path();
    let small = ["--sessions", "2", "--frames", "4", "--size", "160x120"];
    let mut args = vec!["ablation", "--seeds", "3", "--seed", "5", "--out", "seeds"];
    args.extend(small);
    let text = ok(cwd, &args);
    assert!(text.contains("over 3 seeds (5, 6, 7)"), "{text}");
    assert!(text.contains("ALL: ALL − SSD"), "{text}");
    let mut single = vec!["ablation", "--seed", "6", "--out", "six"];
    single.extend(small);
    ok(cwd, &single);
    assert_same_files(&cwd.join("six"), &cwd.join("seeds/seed_6"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(cwd.join("seeds/seeds.json")).expect("seeds.json"))
            .expect("JSON");
    assert_eq!(json["seeds"], serde_json::json!([5, 6, 7]));
    let all = json["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .find(|r| r["row"] == "ALL")
        .expect("ALL row");
    let per_seed: Vec<f64> = all["ap_per_seed"]
        .as_array()
        .expect("per seed")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    let mean = per_seed.iter().sum::<f64>() / 3.0;
    assert!((all["mean_ap"].as_f64().expect("mean") - mean).abs() < 1e-9);
    // The single run's AP of seed 6, from its results.json, is the middle entry.
    let six: serde_json::Value =
        serde_json::from_slice(&std::fs::read(cwd.join("six/results.json")).expect("results.json"))
            .expect("JSON");
    let ap6 = six["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .find(|r| r["name"] == "ALL")
        .and_then(|r| r["summary"]["AP"].as_f64())
        .expect("ALL ap");
    assert!(
        (per_seed[1] - 100.0 * ap6).abs() < 1e-9,
        "{per_seed:?} vs {ap6}"
    );
}
