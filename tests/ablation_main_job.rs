//! The main job end to end: `ardet ablation` on small synthetic sessions prints both tables
//! with every row and the objects table, writes the results (with the `"objects"` key), the
//! plots and the per-row COCO files, and writes the same bytes with 1 and 2 threads (spec §6:
//! deterministic whatever the thread count).

use std::path::Path;
use std::process::Command;

use ardet_tests::ardet_binary;

fn run_ablation(out: &Path, threads: usize) -> String {
    let output = Command::new(ardet_binary())
        .args([
            "ablation",
            "--sessions",
            "2",
            "--frames",
            "6",
            "--size",
            "160x120",
            "--out",
        ])
        .arg(out)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("ardet starts");
    assert!(
        output.status.success(),
        "ablation failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 tables")
}

#[test]
fn ablation_prints_both_tables_and_writes_identical_bytes_with_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    let tables = run_ablation(&one, 1);
    assert_eq!(
        run_ablation(&two, 2),
        tables,
        "printed tables differ between thread counts"
    );
    assert!(
        tables.contains("Table 1") && tables.contains("Table 2"),
        "{tables}"
    );
    for row in [
        "SSD",
        "OC+SSD",
        "SF+OC+SSD",
        "OSM+OC+SSD",
        "ALL",
        "SF+SSD",
        "OSM+SSD",
    ] {
        assert!(
            tables.lines().any(|l| l.starts_with(&format!("{row} "))),
            "row {row} missing:\n{tables}"
        );
    }
    let (a, b) = (
        ardet_tests::output_files(&one),
        ardet_tests::output_files(&two),
    );
    for name in [
        "results.json",
        "ap_per_configuration.png",
        "pr_iou50.png",
        "hist_p_scale.png",
        "hist_p_map.png",
        "results/gt_original.json",
        "results/gt_upright.json",
        "results/all.json",
        "results/sf_oc_ssd.json",
    ] {
        assert!(
            a.contains_key(name),
            "{name} not written; got {:?}",
            a.keys().collect::<Vec<_>>()
        );
    }
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs between 1 and 2 threads");
    }
    // Issue 11: the objects table after Tables 1 and 2, and its numbers in results.json.
    assert!(
        tables.contains("Objects: the object stage after ALL") && tables.contains("ALL+OBJ"),
        "{tables}"
    );
    let results: serde_json::Value =
        serde_json::from_slice(&a["results.json"]).expect("results.json parses");
    let objects = &results["objects"];
    for key in [
        "ap25",
        "ap50",
        "precision",
        "recall",
        "id_switches",
        "fragmentations",
        "mota",
        "idf1",
        "hota",
    ] {
        assert!(objects[key].is_number(), "objects.{key} missing: {objects}");
    }
}

fn run(args: &[&std::ffi::OsStr]) -> String {
    let output = Command::new(ardet_binary())
        .args(args)
        .output()
        .expect("ardet starts");
    assert!(
        output.status.success(),
        "ardet {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8")
}

#[test]
fn recorded_detections_replay_to_the_same_results_as_the_simulated_detector() {
    let dir = tempfile::tempdir().expect("tempdir");
    let data = dir.path().join("data");
    let os = |s: &str| std::ffi::OsString::from(s);
    let synth: Vec<std::ffi::OsString> = [
        "synth",
        "--rooms",
        "2",
        "--frames",
        "5",
        "--width",
        "160",
        "--height",
        "120",
        "--detections",
        "--out",
    ]
    .iter()
    .map(|s| os(s))
    .chain([data.clone().into_os_string()])
    .collect();
    run(&synth.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert!(data.join("room_00/detections.jsonl").exists());
    let ablation = |detector: &str, out: &str| {
        let args: Vec<std::ffi::OsString> = vec![
            os("ablation"),
            os("--from"),
            data.clone().into_os_string(),
            os("--detector"),
            os(detector),
            os("--out"),
            dir.path().join(out).into_os_string(),
        ];
        run(&args.iter().map(|s| s.as_os_str()).collect::<Vec<_>>())
    };
    let simulated = ablation("sim", "sim");
    let recorded = ablation("recorded", "recorded");
    assert_eq!(recorded, simulated);
    let (a, b) = (
        ardet_tests::output_files(&dir.path().join("sim")),
        ardet_tests::output_files(&dir.path().join("recorded")),
    );
    assert_eq!(a["results.json"], b["results.json"]);
    assert_eq!(a["results/all.json"], b["results/all.json"]);
}

/// FNV-1a, 64 bits: a digest to pin output bytes without a hashing dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The default configuration — the paper's Eq. 1 on the sparse points — writes exactly the
/// bytes it wrote before the size estimators, the depth geometry source and the per-row
/// estimator expansion existed (digests recorded with the binary of commit 15185ce on the
/// same arguments). A change here means the paper's default moved: it must not.
#[test]
fn the_default_output_is_byte_identical_to_before_the_size_estimators() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    run_ablation(&out, 2);
    let recorded: [(&str, u64); 14] = [
        ("ap_per_configuration.png", 0xae04_4ca8_7f9e_51a4),
        ("hist_p_map.png", 0x8e11_5753_f3b3_396f),
        ("hist_p_scale.png", 0x5d81_47c2_c551_6b60),
        ("pr_iou50.png", 0xfd19_8e2c_2c0e_0f3b),
        ("results.json", 0x13f1_e9c9_3805_269a),
        ("results/all.json", 0xab2f_6c05_bc32_6c5c),
        ("results/gt_original.json", 0x81c6_3bb5_3ec6_e0b0),
        ("results/gt_upright.json", 0xd66c_0f7a_79bd_5dc3),
        ("results/oc_ssd.json", 0xb0c2_2257_b6ce_f30c),
        ("results/osm_oc_ssd.json", 0x97fa_1813_0b1d_ffd5),
        ("results/osm_ssd.json", 0x6c3e_b9a1_5728_8d5c),
        ("results/sf_oc_ssd.json", 0x9693_fe5b_23ab_ffe4),
        ("results/sf_ssd.json", 0x046c_f237_e7bc_8d95),
        ("results/ssd.json", 0x3822_edc6_58ba_1e82),
    ];
    let written = ardet_tests::output_files(&out);
    assert_eq!(written.len(), recorded.len(), "{:?}", written.keys());
    for (name, digest) in recorded {
        let bytes = written
            .get(name)
            .unwrap_or_else(|| panic!("{name} not written"));
        // Issue 11 added the `"objects"` key at the end of results.json; without it the file
        // is the old one, byte for byte.
        let (bytes, objects) = ardet_tests::split_objects_key(bytes);
        assert_eq!(fnv1a(&bytes), digest, "{name} changed");
        assert_eq!(objects.is_empty(), name != "results.json", "{name}");
    }
}
