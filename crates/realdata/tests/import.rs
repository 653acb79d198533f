//! The import of the realdata folder (`../shared/realdata` beside the workspace). These tests
//! read the real files and FAIL when the folder is missing (the data is research-only and is
//! never copied into the repository; only temporary copies are made, for the error tests).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ardet_core::{BBox, Category};
use ardet_realdata::annotations::Annotations;
use ardet_realdata::geometry::{ardet_box_corners, ardet_from_dataset, ardet_object_pose};
use ardet_realdata::import::{ImportOptions, PointsChoice, import};
use ardet_realdata::source::{Dataset, DatasetKind, F32Array, RealData};
use ardet_session::Session;
use nalgebra::{Point3, Vector3};
use serde_json::Value;

fn realdata() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/realdata");
    assert!(
        p.join("index.json").is_file(),
        "the realdata folder is missing: these tests read {} (../shared/realdata beside the \
         workspace: 5 SUN RGB-D and 3 ScanNet frames, research-only, never copied into the \
         repository). Put it there to run them.",
        p.display()
    );
    p
}

struct Imported {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    sessions: Vec<ardet_realdata::ImportedSession>,
}

/// One import of everything, shared by the read-only tests.
fn imported() -> &'static Imported {
    static CELL: OnceLock<Imported> = OnceLock::new();
    CELL.get_or_init(|| {
        let tmp = tempfile::tempdir().expect("test helper");
        let dir = tmp.path().join("out");
        let sessions =
            import(&realdata(), Dataset::All, ImportOptions::default(), &dir).expect("test helper");
        Imported {
            _tmp: tmp,
            dir,
            sessions,
        }
    })
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).expect("test helper")).expect("test helper")
}

#[test]
fn every_scene_becomes_a_session_with_the_expected_frames_and_objects() {
    let imp = imported();
    let names: Vec<&str> = imp.sessions.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "sunrgbd_000001",
            "sunrgbd_000002",
            "sunrgbd_000003",
            "sunrgbd_000004",
            "sunrgbd_000017",
            "scannet_scene0000_00"
        ]
    );
    let mut entries: Vec<String> = std::fs::read_dir(&imp.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    entries.sort();
    assert_eq!(entries.len(), 6, "no temporary folders left: {entries:?}");
    let sun_objects = [6, 2, 5, 4, 2];
    for (i, s) in imp.sessions.iter().enumerate() {
        let session = Session::read(&s.dir, true).unwrap();
        assert_eq!(session.frames.len(), s.frames);
        let gt = session.gt_original.as_ref().unwrap();
        let gtu = session.gt_upright.as_ref().unwrap();
        let ann = Annotations::read(&s.dir).unwrap();
        if i < 5 {
            assert_eq!(s.kind, DatasetKind::SunRgbd);
            assert_eq!(session.dataset.as_deref(), Some("sunrgbd"));
            assert_eq!(session.frames.len(), 1);
            assert_eq!(
                (session.intrinsics.width, session.intrinsics.height),
                (730, 530)
            );
            assert_eq!(session.frames[0].points_in_world.len(), 50_000);
            // COCO: the bed only.
            assert_eq!(gt[0].instances.len(), 1);
            assert_eq!(
                gt[0].instances[0].category,
                Category::from_name("bed").unwrap()
            );
            assert_eq!(gtu[0].instances.len(), 1);
            assert_eq!(session.objects.len(), sun_objects[i]);
            assert_eq!(ann.frames[0].objects.len(), sun_objects[i]);
            assert_eq!(s.coco_instances, 1);
            assert_eq!(s.annotated_instances, sun_objects[i]);
        } else {
            assert_eq!(s.kind, DatasetKind::ScanNet);
            assert_eq!(session.dataset.as_deref(), Some("scannet"));
            assert_eq!(session.frames.len(), 3);
            assert_eq!(
                (session.intrinsics.width, session.intrinsics.height),
                (1296, 968)
            );
            let ts: Vec<f64> = session.frames.iter().map(|f| f.timestamp_s).collect();
            assert_eq!(ts, [0.0, 1.0, 2.0]);
            let pts: Vec<usize> = session
                .frames
                .iter()
                .map(|f| f.points_in_world.len())
                .collect();
            assert_eq!(pts, [2471, 2986, 6978]);
            // README table: desk + table → dining table in 00000 and 00011; two tables, the
            // TV and the sofa in 00102.
            let cats = |f: usize| {
                let mut c: Vec<(u32, &str)> = gt[f]
                    .instances
                    .iter()
                    .map(|g| (g.object_id, g.category.name()))
                    .collect();
                c.sort();
                c
            };
            assert_eq!(cats(0), [(8, "dining table"), (36, "dining table")]);
            assert_eq!(cats(1), [(8, "dining table"), (36, "dining table")]);
            assert_eq!(
                cats(2),
                [
                    (3, "dining table"),
                    (16, "tv"),
                    (33, "couch"),
                    (35, "dining table")
                ]
            );
            assert_eq!(s.coco_instances, 8);
            let per_frame: Vec<usize> = ann.frames.iter().map(|f| f.objects.len()).collect();
            assert_eq!(per_frame, [5, 8, 10]);
            // Every non-structural scene instance (67 minus walls, floors, ceilings).
            assert_eq!(session.objects.len(), 56);
            assert!(
                session
                    .objects
                    .iter()
                    .any(|o| o.id == 16 && o.category == Some(Category::from_name("tv").unwrap()))
            );
        }
        for f in &session.frames {
            let img = f.image.as_ref().unwrap();
            assert_eq!(
                (img.width, img.height),
                (session.intrinsics.width, session.intrinsics.height)
            );
            assert!(f.image_path.as_deref().unwrap().ends_with(".jpg"));
            assert!(f.truth.is_none());
            let a = f.ar_frame(&session.intrinsics).unwrap();
            assert!(a.depth.is_some() && a.image.is_some());
        }
    }
}

#[test]
fn images_are_the_original_jpeg_bytes() {
    let imp = imported();
    let rd = realdata();
    assert_eq!(
        std::fs::read(imp.dir.join("sunrgbd_000017/images/000000.jpg")).unwrap(),
        std::fs::read(rd.join("sunrgbd/000017.jpg")).unwrap()
    );
    assert_eq!(
        std::fs::read(imp.dir.join("scannet_scene0000_00/images/000002.jpg")).unwrap(),
        std::fs::read(rd.join("scannet/scene0000_00/00102.jpg")).unwrap()
    );
}

#[test]
fn world_points_map_back_to_the_camera_points_and_up_is_plus_y() {
    let imp = imported();
    let data = RealData::open(&realdata(), Dataset::All).unwrap();
    let mut fi = 0;
    for s in &imp.sessions {
        let session = Session::read(&s.dir, false).unwrap();
        for f in &session.frames {
            let rf = &data.frames[fi];
            fi += 1;
            assert_eq!(f.points_in_world.len(), rf.points.rows);
            let k = &session.intrinsics;
            for (i, pw) in f.points_in_world.iter().enumerate().step_by(97) {
                let pc = f.world_from_camera.inverse_transform_point(pw);
                let want = rf.point_camera(i);
                assert!((pc.coords - want).norm() < 1e-5, "{pc:?} vs {want:?}");
                // And it lands on the same pixel.
                let (u, v) = (k.fx * pc.x / pc.z + k.cx, k.fy * pc.y / pc.z + k.cy);
                let (u0, v0) = (k.fx * want.x / want.z + k.cx, k.fy * want.y / want.z + k.cy);
                assert!((u - u0).abs() < 1e-3 && (v - v0).abs() < 1e-3);
            }
            // Gravity in the camera, moved into the world, points down −y.
            let g = f.gravity.in_world(&f.world_from_camera).unwrap();
            assert!((g - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-4, "{g:?}");
        }
    }
    // Box corners: ardet's object pose agrees with M·(dataset corners) and with the frame's
    // camera-frame corners.
    let m = ardet_from_dataset();
    for (f, s) in data.frames.iter().zip(
        imp.sessions
            .iter()
            .flat_map(|s| {
                let session = Session::read(&s.dir, false).unwrap();
                session
                    .frames
                    .into_iter()
                    .map(|f| f.world_from_camera)
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>(),
    ) {
        for o in &f.file.objects {
            let b = &o.box_3d;
            let wfo = ardet_object_pose(&b.center, b.yaw);
            let corners = ardet_box_corners(&wfo, &b.size);
            let (c, sn) = (b.yaw.cos(), b.yaw.sin());
            for (j, sign) in [
                [-1.0, -1.0, -1.0],
                [1.0, -1.0, -1.0],
                [1.0, 1.0, -1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, -1.0, 1.0],
                [1.0, -1.0, 1.0],
                [1.0, 1.0, 1.0],
                [-1.0, 1.0, 1.0],
            ]
            .iter()
            .enumerate()
            {
                let l = Vector3::new(
                    sign[0] * b.size[0] / 2.0,
                    sign[1] * b.size[1] / 2.0,
                    sign[2] * b.size[2] / 2.0,
                );
                let ds = Vector3::from(b.center)
                    + Vector3::new(c * l.x - sn * l.y, sn * l.x + c * l.y, l.z);
                assert!((m * ds - corners[j].coords).norm() < 1e-12);
                let cam = s.inverse_transform_point(&corners[j]);
                let want = Vector3::from(o.box_3d_camera.corners[j]);
                assert!(
                    (cam.coords - want).norm() < 2e-4,
                    "{}: {cam:?} vs {want:?}",
                    f.file.frame_id
                );
            }
        }
    }
}

#[test]
fn depth_maps_are_quarter_resolution_with_sensible_holes() {
    let imp = imported();
    let data = RealData::open(&realdata(), Dataset::All).unwrap();
    let mut fi = 0;
    for s in &imp.sessions {
        let session = Session::read(&s.dir, false).unwrap();
        for f in &session.frames {
            let rf = &data.frames[fi];
            fi += 1;
            let d = f.depth.as_ref().unwrap();
            let k = &session.intrinsics;
            assert_eq!(
                (d.intrinsics.width, d.intrinsics.height),
                (k.width / 4, k.height / 4)
            );
            assert_eq!(d.intrinsics.fx, k.fx / 4.0);
            assert_eq!(d.intrinsics.cy, k.cy / 4.0);
            let holes =
                d.data_m.iter().filter(|z| **z == 0.0).count() as f64 / d.data_m.len() as f64;
            let (lo, hi) = match s.kind {
                DatasetKind::SunRgbd => (0.02, 0.5),
                DatasetKind::ScanNet => (0.0, 0.5),
            };
            assert!(
                (lo..hi).contains(&holes),
                "{}: hole fraction {holes}",
                rf.file.frame_id
            );
            assert!(
                d.data_m
                    .iter()
                    .all(|z| *z == 0.0 || (0.05..10.0).contains(z))
            );
            // The frame's own points agree with the map where they fall: SUN RGB-D's points
            // made it (exact to the millimetre at the minimum), ScanNet's visible vertices
            // passed the same kind of z-test.
            let view = d.view().unwrap();
            let mut errs = Vec::new();
            for i in 0..rf.points.rows {
                let p = rf.point_camera(i);
                let u = (d.intrinsics.fx * p.x / p.z + d.intrinsics.cx).floor();
                let v = (d.intrinsics.fy * p.y / p.z + d.intrinsics.cy).floor();
                if u < 0.0 || v < 0.0 {
                    continue;
                }
                if let Some(z) = view.at(u as u32, v as u32) {
                    assert!(
                        z as f64 <= p.z + 0.0006,
                        "depth {z} behind a point at {}",
                        p.z
                    );
                    errs.push(p.z - z as f64);
                }
            }
            errs.sort_by(f64::total_cmp);
            let median = errs[errs.len() / 2];
            let tol = match s.kind {
                DatasetKind::SunRgbd => 0.05,
                DatasetKind::ScanNet => 0.1,
            };
            assert!(
                median < tol,
                "{}: median point − depth {median}",
                rf.file.frame_id
            );
        }
    }
}

fn iou(a: &BBox, b: &BBox) -> f64 {
    a.iou(b)
}

#[test]
fn upright_ground_truth_follows_the_roll() {
    let imp = imported();
    for s in &imp.sessions {
        let session = Session::read(&s.dir, false).unwrap();
        let (o, u) = (session.gt_original.unwrap(), session.gt_upright.unwrap());
        let mut orient = ardet_orient::GravityOrientation::default();
        for ((go, gu), f) in o.iter().zip(&u).zip(&session.frames) {
            let view = orient
                .upright_view(&session.intrinsics, &f.world_from_camera, &f.gravity)
                .unwrap();
            assert_eq!(
                (gu.width, gu.height),
                (view.intrinsics.width, view.intrinsics.height)
            );
            assert_eq!(
                (go.width, go.height),
                (session.intrinsics.width, session.intrinsics.height)
            );
            for (a, b) in go.instances.iter().zip(&gu.instances) {
                assert_eq!(a.object_id, b.object_id);
                assert!(b.bbox.x0 >= 0.0 && b.bbox.x1 <= gu.width as f64);
                assert!(b.bbox.y0 >= 0.0 && b.bbox.y1 <= gu.height as f64);
                let back = b.bbox.mapped(&view.original_from_upright);
                match s.kind {
                    // |roll| < 1°: the upright boxes are the original ones, shifted by the
                    // canvas.
                    DatasetKind::ScanNet => {
                        assert!(view.roll_rad.abs() < 1f64.to_radians());
                        // (`back` is the hull of the mapped corners: a few px larger.)
                        assert!(iou(&back, &a.bbox) > 0.93, "{back:?} vs {:?}", a.bbox);
                        for (p, q) in [
                            (back.x0, a.bbox.x0),
                            (back.y0, a.bbox.y0),
                            (back.x1, a.bbox.x1),
                            (back.y1, a.bbox.y1),
                        ] {
                            // Rotating by θ moves a tight box's edges by ≲ (w + h)·sin|θ|,
                            // mapping the hull back once more.
                            let tol = 1.0
                                + 2.0
                                    * (a.bbox.width() + a.bbox.height())
                                    * view.roll_rad.abs().sin();
                            assert!((p - q).abs() < tol, "{back:?} vs {:?}", a.bbox);
                        }
                        assert!(
                            (b.bbox.width() - a.bbox.width()).abs() < 0.03 * a.bbox.width() + 2.0
                        );
                    }
                    // Up to 12° roll: the ellipse rule grows a box, less than the corner hull.
                    DatasetKind::SunRgbd => {
                        let hull = a.bbox.mapped(&view.upright_from_original);
                        assert!(b.bbox.area() <= hull.area() + 1e-6);
                        assert!(iou(&back, &a.bbox) > 0.7);
                    }
                }
            }
        }
    }
}

#[test]
fn scannet_upright_rule_reproduces_the_original_boxes() {
    // The rule behind the upright ScanNet boxes (tight box of the visible vertices) gives the
    // realdata box_2d back in the original camera.
    let data = RealData::open(&realdata(), Dataset::ScanNet).unwrap();
    for f in &data.frames {
        let col = f.points.column("instance_id").unwrap();
        let k = &f.file.intrinsics;
        for o in &f.file.objects {
            let iid = o.instance_id.unwrap() as f32;
            let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
            for i in (0..f.points.rows).filter(|&i| f.points.row(i)[col] == iid) {
                let p = f.point_camera(i);
                let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
                (x0, y0, x1, y1) = (x0.min(u), y0.min(v), x1.max(u), y1.max(v));
            }
            let b = o.box_2d;
            for (got, want) in [x0, y0, x1, y1].iter().zip(b) {
                assert!(
                    (got - want).abs() < 0.01,
                    "{}: {got} vs {want}",
                    f.file.frame_id
                );
            }
        }
    }
}

#[test]
fn gt_fields_follow_the_frame_files() {
    let imp = imported();
    let session = Session::read(&imp.dir.join("sunrgbd_000001"), false).unwrap();
    let bed = &session.gt_original.as_ref().unwrap()[0].instances[0];
    assert_eq!(bed.object_id, 0);
    assert_eq!(bed.bbox, BBox::new(327.5, 151.5, 673.5, 471.5).unwrap());
    assert_eq!(bed.area_px, 346.0 * 320.0);
    assert!(!bed.truncated); // 0.019 outside
    assert_eq!(bed.visible_fraction, 1.0);
    assert_eq!(bed.extent_m, [2.30207, 1.887584, 1.969614]);
    // Camera at the origin: the distance is the norm of the box centre.
    let c = Vector3::<f64>::new(1.047307, 4.168696, -0.246859);
    assert!((bed.distance_m - c.norm()).abs() < 1e-9);
    assert!(
        bed.view_azimuth_rad > -std::f64::consts::PI
            && bed.view_azimuth_rad <= std::f64::consts::PI
    );
    let s = Session::read(&imp.dir.join("scannet_scene0000_00"), false).unwrap();
    let desk = s.gt_original.as_ref().unwrap()[0]
        .instances
        .iter()
        .find(|g| g.object_id == 8)
        .unwrap();
    let frame = read_json(&realdata().join("scannet/scene0000_00/00000.frame.json"));
    let o = frame["objects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["instance_id"] == 8)
        .unwrap();
    assert_eq!(
        desk.visible_fraction,
        o["visible_fraction"].as_f64().unwrap()
    );
    assert_eq!(
        desk.truncated,
        !o["box_3d_projected_truncation"]
            .as_f64()
            .is_some_and(|t| t < 0.1)
    );
    // Azimuth: the same object seen from the three frames gives comparable values.
    let az: Vec<f64> = s.gt_original.as_ref().unwrap()[..2]
        .iter()
        .map(|g| {
            g.instances
                .iter()
                .find(|i| i.object_id == 8)
                .unwrap()
                .view_azimuth_rad
        })
        .collect();
    assert!((az[0] - az[1]).abs() < 0.5, "{az:?}");
}

#[test]
fn apparent_widths_match_verification_json_for_all_42_objects() {
    let imp = imported();
    let ver = read_json(&realdata().join("verification.json"));
    let mut by_frame: BTreeMap<String, Vec<ardet_realdata::annotations::AnnotatedObject>> =
        BTreeMap::new();
    for s in &imp.sessions {
        for f in Annotations::read(&s.dir).unwrap().frames {
            by_frame.insert(f.frame_id, f.objects);
        }
    }
    let r4 = |x: f64| (x * 1e4).round() / 1e4;
    let objs = ver["objects"].as_array().unwrap();
    assert_eq!(objs.len(), 42);
    for v in objs {
        let fid = v["frame_id"].as_str().unwrap();
        let j = v["index"].as_u64().unwrap() as usize;
        let a = &by_frame[fid][j];
        assert_eq!(a.name, v["name"].as_str().unwrap(), "{fid} {j}");
        let want = v["gt_apparent_width"].as_f64().unwrap();
        assert_eq!(
            r4(a.true_width_m),
            want,
            "{fid} {j} {}: {}",
            a.name,
            a.true_width_m
        );
        let size = v["gt_size"].as_array().unwrap();
        assert_eq!(r4(a.true_height_m), size[2].as_f64().unwrap());
        assert_eq!(
            r4(a.true_max_horizontal_m),
            size[0].as_f64().unwrap().max(size[1].as_f64().unwrap())
        );
        assert_eq!(
            a.untruncated,
            v["proj3d_truncation"].as_f64().unwrap() < 0.1
        );
        assert_eq!(a.coco.as_deref(), v["coco"].as_str());
    }
}

fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("test helper") {
            let p = e.expect("test helper").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).expect("test helper").to_path_buf(),
                    std::fs::read(&p).expect("test helper"),
                );
            }
        }
    }
    out
}

#[test]
fn sampled_imports_are_deterministic_and_keep_n_points() {
    let rd = realdata();
    let tmp = tempfile::tempdir().unwrap();
    let opts = ImportOptions {
        points: PointsChoice::Sample(100),
        seed: 7,
    };
    let a = import(&rd, Dataset::All, opts, &tmp.path().join("a")).unwrap();
    let b = import(&rd, Dataset::All, opts, &tmp.path().join("b")).unwrap();
    assert!(
        a.iter()
            .all(|s| s.points_per_frame.iter().all(|n| *n == 100))
    );
    let (fa, fb) = (files(&tmp.path().join("a")), files(&tmp.path().join("b")));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    assert!(fa.len() >= 6 * 6, "{}", fa.len());
    for (k, v) in &fa {
        assert!(v == &fb[k], "{} differs", k.display());
    }
    for s in &b {
        let session = Session::read(&s.dir, false).unwrap();
        assert!(
            session
                .frames
                .iter()
                .all(|f| f.points_in_world.len() == 100)
        );
    }
    // One data set alone samples the same points as both together; another seed differs.
    let c = import(&rd, Dataset::ScanNet, opts, &tmp.path().join("c")).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(
        std::fs::read(c[0].dir.join("frames.jsonl")).unwrap(),
        fa[Path::new("scannet_scene0000_00/frames.jsonl")]
    );
    let d = import(
        &rd,
        Dataset::SunRgbd,
        ImportOptions { seed: 8, ..opts },
        &tmp.path().join("d"),
    )
    .unwrap();
    assert_eq!(d.len(), 5);
    assert_ne!(
        std::fs::read(d[0].dir.join("frames.jsonl")).unwrap(),
        fa[Path::new("sunrgbd_000001/frames.jsonl")]
    );
    // Importing again over existing sessions replaces them, leaving no temporary folders.
    let again = import(&rd, Dataset::ScanNet, opts, &tmp.path().join("a")).unwrap();
    assert_eq!(again.len(), 1);
    assert_eq!(files(&tmp.path().join("a")), fa);
}

/// A writable copy of the realdata files the importer reads (no checks/, tools/, raw/).
fn copy_realdata(dst: &Path) {
    fn walk(src: &Path, dst: &Path) {
        std::fs::create_dir_all(dst).expect("test helper");
        for e in std::fs::read_dir(src).expect("test helper") {
            let e = e.expect("test helper");
            let name = e.file_name();
            let (s, d) = (e.path(), dst.join(&name));
            if s.is_dir() {
                if !matches!(
                    name.to_str(),
                    Some("checks" | "tools" | "raw" | "__pycache__")
                ) {
                    walk(&s, &d);
                }
            } else {
                std::fs::write(&d, std::fs::read(&s).expect("test helper")).expect("test helper");
            }
        }
    }
    walk(&realdata(), dst);
}

fn edit_json(p: &Path, f: impl FnOnce(&mut Value)) {
    let mut v = read_json(p);
    f(&mut v);
    std::fs::write(p, serde_json::to_string_pretty(&v).expect("test helper")).expect("test helper");
}

fn import_err(rd: &Path, which: Dataset) -> String {
    let out = rd.parent().expect("test helper").join("out");
    let e = import(rd, which, ImportOptions::default(), &out)
        .expect_err("the import must fail")
        .to_string();
    // Nothing half-written: every input is checked before the first session is written.
    assert!(
        !out.exists()
            || std::fs::read_dir(&out)
                .expect("test helper")
                .next()
                .is_none(),
        "output left behind after: {e}"
    );
    e
}

#[test]
fn bad_inputs_are_rejected_naming_file_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let rd = tmp.path().join("realdata");
    copy_realdata(&rd);
    // A truncated array.
    let bin = rd.join("sunrgbd/000002.points.bin");
    let bytes = std::fs::read(&bin).unwrap();
    std::fs::write(&bin, &bytes[..bytes.len() - 10]).unwrap();
    let e = import_err(&rd, Dataset::SunRgbd);
    assert!(
        e.contains("sunrgbd/000002.points.bin") && e.contains("bytes") && e.contains("1199990"),
        "{e}"
    );
    std::fs::write(&bin, &bytes).unwrap();
    // A wrong dtype in a header.
    let hdr = rd.join("scannet/scene0000_00/vertices.json");
    let text = std::fs::read_to_string(&hdr).unwrap();
    std::fs::write(&hdr, text.replace("\"float32\"", "\"float64\"")).unwrap();
    let e = import_err(&rd, Dataset::ScanNet);
    assert!(e.contains("vertices.json") && e.contains("dtype"), "{e}");
    std::fs::write(&hdr, &text).unwrap();
    // A header whose bytes disagree with its shape.
    let hdr = rd.join("sunrgbd/000003.points.json");
    let text = std::fs::read_to_string(&hdr).unwrap();
    std::fs::write(&hdr, text.replace("1200000", "1200004")).unwrap();
    let e = import_err(&rd, Dataset::All);
    assert!(
        e.contains("sunrgbd/000003.points.json") && e.contains("bytes"),
        "{e}"
    );
    std::fs::write(&hdr, &text).unwrap();
    // A frame JSON with a missing field.
    let fj = rd.join("sunrgbd/000001.frame.json");
    let orig = std::fs::read(&fj).unwrap();
    edit_json(&fj, |v| {
        v["objects"][3].as_object_mut().unwrap().remove("box_2d");
    });
    let e = import_err(&rd, Dataset::All);
    assert!(
        e.contains("sunrgbd/000001.frame.json")
            && e.contains("objects[3].box_2d")
            && e.contains("missing"),
        "{e}"
    );
    // A box with 3 numbers.
    edit_json(&fj, |v| {
        v["objects"][3]["box_2d"] = serde_json::json!([1.0, 2.0, 3.0]);
    });
    let e = import_err(&rd, Dataset::SunRgbd);
    assert!(
        e.contains("sunrgbd/000001.frame.json") && e.contains("objects[3].box_2d"),
        "{e}"
    );
    // A required-but-nullable field left out.
    std::fs::write(&fj, &orig).unwrap();
    edit_json(&fj, |v| {
        v["objects"][1].as_object_mut().unwrap().remove("coco");
    });
    let e = import_err(&rd, Dataset::SunRgbd);
    assert!(e.contains("objects[1].coco"), "{e}");
    // Gravity that is not Rᵀ·(0, 0, −1).
    std::fs::write(&fj, &orig).unwrap();
    edit_json(&fj, |v| v["gravity_camera"][0] = serde_json::json!(-0.25));
    let e = import_err(&rd, Dataset::SunRgbd);
    assert!(
        e.contains("sunrgbd/000001.frame.json") && e.contains("gravity_camera"),
        "{e}"
    );
    std::fs::write(&fj, &orig).unwrap();
    // ScanNet frames of one session with different intrinsics.
    let sj = rd.join("scannet/scene0000_00/00011.frame.json");
    let sorig = std::fs::read(&sj).unwrap();
    edit_json(&sj, |v| v["intrinsics"]["fx"] = serde_json::json!(1000.0));
    let e = import_err(&rd, Dataset::ScanNet);
    assert!(
        e.contains("00011.frame.json") && e.contains("intrinsics"),
        "{e}"
    );
    std::fs::write(&sj, &sorig).unwrap();
    // Paths that leave the folder.
    let ij = rd.join("index.json");
    let iorig = std::fs::read(&ij).unwrap();
    edit_json(&ij, |v| {
        v["frames"][0]["frame_json"] = serde_json::json!("../realdata/sunrgbd/000001.frame.json")
    });
    let e = import_err(&rd, Dataset::All);
    assert!(
        e.contains("index.json") && e.contains("frames[0].frame_json") && e.contains(".."),
        "{e}"
    );
    std::fs::write(&ij, &iorig).unwrap();
    edit_json(&ij, |v| {
        v["scenes"][1] = serde_json::json!("/etc/scene.json")
    });
    let e = import_err(&rd, Dataset::ScanNet);
    assert!(e.contains("index.json") && e.contains("scenes[1]"), "{e}");
    std::fs::write(&ij, &iorig).unwrap();
    edit_json(&fj, |v| {
        v["points"]["file"] = serde_json::json!("../sunrgbd/000002.points.bin")
    });
    let e = import_err(&rd, Dataset::SunRgbd);
    assert!(
        e.contains("000001.frame.json") && e.contains("points.file"),
        "{e}"
    );
    std::fs::write(&fj, &orig).unwrap();
    // And the repaired copy imports.
    assert_eq!(
        import(
            &rd,
            Dataset::All,
            ImportOptions::default(),
            &tmp.path().join("ok")
        )
        .unwrap()
        .len(),
        6
    );
}

#[test]
fn a_missing_realdata_folder_is_an_error_naming_index_json() {
    let tmp = tempfile::tempdir().unwrap();
    let e = import(
        tmp.path(),
        Dataset::All,
        ImportOptions::default(),
        &tmp.path().join("o"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("index.json"), "{e}");
}

#[test]
fn array_reader_checks_length_before_reading() {
    let rd = realdata();
    let a = F32Array::read(
        &rd.join("scannet/scene0000_00/00000.points.bin"),
        &rd.join("scannet/scene0000_00/00000.points.json"),
    )
    .unwrap();
    assert_eq!((a.rows, a.cols), (2471, 9));
    assert_eq!(a.column("instance_id"), Some(6));
    let p = Point3::new(a.row(0)[0], a.row(0)[1], a.row(0)[2]);
    assert!(p.z > 0.05);
}
