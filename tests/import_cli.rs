//! `ardet import`: the command-line contract, on the realdata folder beside the workspace
//! (`../shared/realdata`; the test fails when it is missing).

use ardet_tests::cli::{ardet, realdata};

#[test]
fn import_writes_one_session_per_scene_and_reports_bad_input_in_one_line() {
    let rd = realdata();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("real");
    let (code, stdout, stderr) = ardet(&[
        "import",
        "scannet",
        rd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "100",
        "--seed",
        "3",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(
        stdout.starts_with(
            "scannet_scene0000_00: 3 frames, 100/100/100 points per frame, 8 COCO objects / 23 objects"
        ),
        "{stdout}"
    );
    assert!(out.join("scannet_scene0000_00/session.json").is_file());

    let (code, stdout, _) = ardet(&[
        "import",
        "sunrgbd",
        rd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert_eq!(stdout.lines().count(), 5, "{stdout}");
    assert!(
        stdout.contains(
            "sunrgbd_000001: 1 frame, 50000 points per frame, 1 COCO objects / 6 objects"
        ),
        "{stdout}"
    );

    // Bad input: one line naming the file, exit 1.
    let (code, _, stderr) = ardet(&[
        "import",
        "realdata",
        tmp.path().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: ") && stderr.contains("index.json"),
        "{stderr}"
    );
    let (code, _, stderr) = ardet(&[
        "import",
        "realdata",
        rd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "some",
    ]);
    assert_eq!(code, 2, "{stderr}"); // clap's usage error
}
