//! The session format on generated sessions: write → read round trips (poses, points, depth
//! to the millimetre, ground truth), deterministic bytes, and every bad file refused naming
//! the file, the line and the field. (Here, not in `ardet-session`, because the sessions come
//! from the generator, which depends on the format crate.)
#![allow(clippy::unwrap_used)]

use std::path::Path;

use ardet_core::Intrinsics;
use ardet_session::image::{write_depth_png, write_png};
use ardet_session::{DepthMap, RgbImage, Session};
use ardet_synth::generate::{FurnitureSource, SynthConfig, generate_session};

fn small() -> Session {
    let mut c = SynthConfig {
        furniture: FurnitureSource::Builtin,
        ..SynthConfig::default()
    };
    c.trajectory.frames = [3, 3];
    c.render.width = 64;
    c.render.height = 48;
    c.render.images = true;
    generate_session(1, &c).unwrap()
}

#[test]
fn write_then_read_round_trips() {
    let s = small();
    let tmp = tempfile::tempdir().unwrap();
    s.write(tmp.path()).unwrap();
    let back = Session::read(tmp.path(), true).unwrap();
    assert_eq!(back.intrinsics, s.intrinsics);
    assert_eq!(back.frames.len(), 3);
    for (a, b) in back.frames.iter().zip(&s.frames) {
        assert_eq!(a.image, b.image);
        assert_eq!(a.points_in_world.len(), b.points_in_world.len());
        for (p, q) in a.points_in_world.iter().zip(&b.points_in_world) {
            assert!((p - q).norm() < 1e-12);
        }
        assert!(
            (a.world_from_camera.translation.vector - b.world_from_camera.translation.vector)
                .norm()
                < 1e-12
        );
        assert!(
            a.world_from_camera
                .rotation
                .angle_to(&b.world_from_camera.rotation)
                < 1e-9
        );
        assert_eq!(
            a.truth.as_ref().map(|t| t.hold),
            b.truth.as_ref().map(|t| t.hold)
        );
    }
    assert_eq!(back.objects.len(), s.objects.len());
    let (ga, gb) = (back.gt_upright.unwrap(), s.gt_upright.unwrap());
    assert_eq!(ga.len(), gb.len());
    for (a, b) in ga.iter().zip(&gb) {
        assert_eq!(a.instances, b.instances);
        assert_eq!((a.width, a.height), (b.width, b.height));
    }
}

fn broken(edit: impl Fn(&Path)) -> String {
    let tmp = tempfile::tempdir().unwrap();
    small().write(tmp.path()).unwrap();
    edit(tmp.path());
    Session::read(tmp.path(), false).unwrap_err().to_string()
}

fn edit_line(dir: &Path, line: usize, f: impl Fn(&str) -> String) {
    let p = dir.join("frames.jsonl");
    let text = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_owned() })
        .collect();
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
}

#[test]
fn bad_files_are_rejected_naming_file_line_and_field() {
    let e = broken(|d| edit_line(d, 2, |l| l[..l.len() / 2].to_owned()));
    assert!(
        e.contains("frames.jsonl:2") && e.contains("truncated"),
        "{e}"
    );
    let e = broken(|d| {
        edit_line(d, 3, |l| {
            l.replacen("\"timestamp_s\":2.0", "\"timestamp_s\":NaN", 1)
        })
    });
    assert!(e.contains("frames.jsonl:3"), "{e}");
    let e = broken(|d| edit_line(d, 1, |l| l.replacen("\"timestamp_s\":0.0,", "", 1)));
    assert!(
        e.contains("frames.jsonl:1") && e.contains("timestamp_s") && e.contains("missing"),
        "{e}"
    );
    let e = broken(|d| {
        edit_line(d, 2, |l| {
            l.replacen("\"translation_m\":[", "\"translation_m\":[null,", 1)
        })
    });
    assert!(
        e.contains("frames.jsonl:2") && e.contains("translation_m"),
        "{e}"
    );
    let e = broken(|d| {
        let p = d.join("session.json");
        let t = std::fs::read_to_string(&p)
            .unwrap()
            .replace("\"version\": 1", "\"version\": 2");
        std::fs::write(&p, t).unwrap();
    });
    assert!(e.contains("session.json") && e.contains("version 2"), "{e}");
    let e = broken(|d| {
        let p = d.join("frames.jsonl");
        let t = std::fs::read_to_string(&p).unwrap();
        let keep: Vec<&str> = t.lines().take(2).collect();
        std::fs::write(&p, keep.join("\n") + "\n").unwrap();
    });
    assert!(e.contains("n_frames"), "{e}");
    let e = broken(|d| std::fs::remove_file(d.join("session.json")).unwrap());
    assert!(e.contains("session.json"), "{e}");
}

fn with_depth(mut s: Session) -> Session {
    let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 12).unwrap();
    let mut data_m: Vec<f32> = (0..16 * 12).map(|i| 0.3 + i as f32 * 0.0437).collect();
    data_m[0] = 0.0; // hole
    data_m[1] = f32::NAN; // hole
    data_m[2] = 70.0; // beyond 65.535 m: written as a hole
    data_m[3] = 65.535; // the largest value that fits
    data_m[4] = 0.0004; // rounds to 0 mm: a hole
    s.frames[0].depth = Some(DepthMap {
        intrinsics: k,
        data_m,
    });
    s.dataset = Some("test".into());
    s
}

#[test]
fn depth_maps_round_trip_to_the_millimetre() {
    let s = with_depth(small());
    let tmp = tempfile::tempdir().unwrap();
    s.write(tmp.path()).unwrap();
    let line = std::fs::read_to_string(tmp.path().join("frames.jsonl")).unwrap();
    assert!(line.contains(r#""depth":{"intrinsics":{"#), "{line}");
    assert!(tmp.path().join("depth/000000.png").exists());
    let back = Session::read(tmp.path(), false).unwrap();
    assert_eq!(back.dataset.as_deref(), Some("test"));
    let (a, b) = (
        back.frames[0].depth.as_ref().unwrap(),
        s.frames[0].depth.as_ref().unwrap(),
    );
    assert_eq!(a.intrinsics, b.intrinsics);
    assert_eq!(
        back.frames[0].depth_path.as_deref(),
        Some("depth/000000.png")
    );
    assert_eq!(&a.data_m[..5], &[0.0, 0.0, 0.0, 65.535, 0.0]);
    for (x, y) in a.data_m.iter().zip(&b.data_m).skip(5) {
        assert!((x - y).abs() <= 0.0005 + 1e-6, "{x} vs {y}");
    }
    assert!(back.frames[1].depth.is_none() && back.frames[1].depth_path.is_none());
    let f = back.frames[0].ar_frame(&back.intrinsics).unwrap();
    assert_eq!(f.depth.unwrap().width(), 16);
    // Deterministic bytes.
    let tmp2 = tempfile::tempdir().unwrap();
    s.write(tmp2.path()).unwrap();
    for name in ["depth/000000.png", "frames.jsonl", "session.json"] {
        assert_eq!(
            std::fs::read(tmp.path().join(name)).unwrap(),
            std::fs::read(tmp2.path().join(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn a_depth_png_of_the_wrong_size_or_type_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    with_depth(small()).write(tmp.path()).unwrap();
    let p = tmp.path().join("depth/000000.png");
    let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 15, 12).unwrap();
    write_depth_png(
        &p,
        &DepthMap {
            intrinsics: k,
            data_m: vec![1.0; 15 * 12],
        },
    )
    .unwrap();
    let e = Session::read(tmp.path(), false).unwrap_err().to_string();
    assert!(
        e.contains("frames.jsonl:1") && e.contains("depth.intrinsics.width") && e.contains("15"),
        "{e}"
    );
    let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 11).unwrap();
    write_depth_png(
        &p,
        &DepthMap {
            intrinsics: k,
            data_m: vec![1.0; 16 * 11],
        },
    )
    .unwrap();
    let e = Session::read(tmp.path(), false).unwrap_err().to_string();
    assert!(
        e.contains("frames.jsonl:1") && e.contains("depth.intrinsics.height"),
        "{e}"
    );
    write_png(
        &p,
        &RgbImage {
            width: 16,
            height: 12,
            data: vec![0; 3 * 16 * 12],
        },
    )
    .unwrap();
    let e = Session::read(tmp.path(), false).unwrap_err().to_string();
    assert!(
        e.contains("frames.jsonl:1") && e.contains("depth.path") && e.contains("16-bit"),
        "{e}"
    );
    std::fs::remove_file(&p).unwrap();
    let e = Session::read(tmp.path(), false).unwrap_err().to_string();
    assert!(
        e.contains("frames.jsonl:1") && e.contains("depth.path"),
        "{e}"
    );
}

#[test]
fn paths_outside_the_session_folder_are_rejected() {
    for bad in [
        "../x.png",
        "images/../../x.png",
        "/etc/x.png",
        "C:/x.png",
        "",
    ] {
        let e = broken(|d| {
            edit_line(d, 2, |l| {
                l.replacen("\"images/000001.png\"", &format!("{bad:?}"), 1)
            })
        });
        assert!(
            e.contains("frames.jsonl:2") && e.contains("image"),
            "{bad}: {e}"
        );
    }
    let e = broken(|d| {
        write_depth_png(
            &d.join("depth/000000.png"),
            &DepthMap {
                intrinsics: Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 12).unwrap(),
                data_m: vec![1.0; 16 * 12],
            },
        )
        .unwrap();
        edit_line(d, 1, |l| {
            l.replacen(
                "\"image\":",
                r#""depth":{"path":"../depth/000000.png","intrinsics":{"fx":8.0,"fy":8.0,"cx":8.0,"cy":6.0,"width":16,"height":12}},"image":"#,
                1,
            )
        })
    });
    assert!(
        e.contains("frames.jsonl:1") && e.contains("depth.path") && e.contains(".."),
        "{e}"
    );
    // The writer refuses them too.
    let mut s = small();
    s.frames[1].image_path = Some("../escape.png".into());
    let tmp = tempfile::tempdir().unwrap();
    let e = s.write(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("frames.jsonl:2") && e.contains("image"), "{e}");
    assert!(!tmp.path().parent().unwrap().join("escape.png").exists());
}

#[test]
fn files_without_depth_or_dataset_still_read() {
    let tmp = tempfile::tempdir().unwrap();
    small().write(tmp.path()).unwrap();
    let text = std::fs::read_to_string(tmp.path().join("frames.jsonl")).unwrap();
    assert!(!text.contains("depth"));
    assert!(
        !std::fs::read_to_string(tmp.path().join("session.json"))
            .unwrap()
            .contains("dataset")
    );
    // An explicit null is "no depth" too.
    edit_line(tmp.path(), 2, |l| {
        l.replacen("\"image\":", "\"depth\":null,\"image\":", 1)
    });
    let s = Session::read(tmp.path(), true).unwrap();
    assert!(s.dataset.is_none());
    assert!(
        s.frames
            .iter()
            .all(|f| f.depth.is_none() && f.depth_path.is_none())
    );
    assert!(s.frames.iter().all(|f| f.image.is_some()));
}

#[test]
fn nan_is_refused_by_the_writer() {
    let mut s = small();
    s.frames[1].points_in_world[0].y = f64::NAN;
    let tmp = tempfile::tempdir().unwrap();
    let e = s.write(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("points_in_world[0]") && e.contains(":2:"), "{e}");
}
