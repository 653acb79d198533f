//! `ardet synth --assets`, `ardet ablation --assets` and `ardet ablation --tide`: the
//! command-line contracts. The asset tests read `../shared/assets` beside the workspace and
//! fail when it is missing.

use ardet_tests::cli::{ardet, assets};

#[test]
fn synth_with_assets_writes_rendered_sessions_with_3d_boxes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("aw");
    let a = assets();
    let (code, _, stderr) = ardet(&[
        "synth",
        "--assets",
        a.to_str().unwrap(),
        "--rooms",
        "1",
        "--frames",
        "3",
        "--images",
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let session: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("room_00/session.json")).unwrap())
            .unwrap();
    let objects = session["objects"]
        .as_array()
        .expect("objects with 3D boxes");
    assert!(objects.len() >= 3, "{objects:?}");
    for o in objects {
        assert_eq!(o["extent_m"].as_array().map(Vec::len), Some(3));
        assert!(o["world_from_object"]["translation_m"].is_array());
    }
    let credits = std::fs::read_to_string(out.join("ATTRIBUTION.txt")).unwrap();
    assert!(
        credits.contains("Kenney") && credits.contains("CC-BY-3.0"),
        "{credits}"
    );
    for i in 0..3 {
        let img = image::open(out.join(format!("room_00/images/{i:06}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (160, 120));
    }
    // A folder that is not an asset library: one line naming it.
    let (code, _, stderr) = ardet(&[
        "synth",
        "--assets",
        tmp.path().to_str().unwrap(),
        "--rooms",
        "1",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

#[test]
fn ablation_tide_writes_the_breakdown_of_every_row() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("abl");
    let (code, stdout, stderr) = ardet(&[
        "ablation",
        "--sessions",
        "1",
        "--frames",
        "5",
        "--size",
        "160x120",
        "--tide",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("Where the errors go"), "{stdout}");
    assert!(stdout.contains("SF+OC+SSD vs OC+SSD"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tide.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for r in rows {
        for e in ["Cls", "Loc", "Both", "Dupe", "Bkg", "Miss"] {
            assert!(r["dap"][e].as_f64().is_some_and(|v| v >= 0.0), "{r}");
            assert!(r["counts"][e].is_u64(), "{r}");
        }
    }
    assert!(!json["module_effects"].as_array().unwrap().is_empty());
}
