//! The size study on the real frames of `../shared/realdata` (FAILS when the folder is
//! missing): the scale filter's measurement on imported sessions reproduces the realdata
//! README's independent numpy check object by object, and `study::run` reports the schema
//! `ardet study sizes --json` promises, deterministically.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ardet_core::{BBox, Category, Detection, ScaleContext, ScaleFilter, UprightView};
use ardet_realdata::import::{ImportOptions, import};
use ardet_realdata::source::Dataset;
use ardet_realdata::study::{self, StudyConfig, StudySession};
use ardet_scale::{PaperScaleFilter, ScaleDb, ScaleFilterConfig, SizeEstimator};
use serde_json::Value;

fn realdata() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/realdata");
    assert!(
        p.join("index.json").is_file(),
        "the realdata folder is missing: these tests read {} (../shared/realdata beside the \
         workspace; research-only, never copied into the repository)",
        p.display()
    );
    p
}

/// All sessions, imported once with every point.
fn sessions() -> &'static [StudySession] {
    static CELL: OnceLock<(tempfile::TempDir, Vec<StudySession>)> = OnceLock::new();
    &CELL
        .get_or_init(|| {
            let tmp = tempfile::tempdir().expect("tempdir");
            let dir = tmp.path().join("real");
            import(&realdata(), Dataset::All, ImportOptions::default(), &dir).expect("import");
            let sessions = study::load_sessions(&dir).expect("load");
            (tmp, sessions)
        })
        .1
}

fn verification() -> Value {
    let text = std::fs::read_to_string(realdata().join("verification.json"))
        .expect("verification.json of the realdata folder");
    serde_json::from_str(&text).expect("valid JSON")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut v = v;
    for key in path {
        v = &v[*key];
    }
    v.as_f64()
        .unwrap_or_else(|| panic!("verification.json: {path:?} is not a number"))
}

/// In the original view, with every point, the filter's Eq. 1 (d = ‖median‖) and its
/// camera-depth variant give, for all 42 objects, the ratios the realdata README's numpy
/// check computed (`h_ratio_design`, `w_ratio_apparent_design`; `h_ratio`,
/// `w_ratio_apparent`), to 0.5 %. This pins the importer (points through
/// the +y-up world and back, intrinsics, boxes) and the filter to an independent reference.
#[test]
fn the_filter_reproduces_the_numpy_check_for_every_object() {
    let v = verification();
    let objects = v["objects"].as_array().expect("objects");
    assert_eq!(objects.len(), 42);
    let mut checked = 0;
    for o in objects {
        let frame_id = o["frame_id"].as_str().expect("frame_id");
        let b: Vec<f64> = o["box_2d"]
            .as_array()
            .expect("box_2d")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        let (s, annotated) = sessions()
            .iter()
            .find_map(|s| {
                s.annotations
                    .frames
                    .iter()
                    .find(|f| f.frame_id == frame_id)
                    .map(|f| (s, f))
            })
            .unwrap_or_else(|| panic!("{frame_id} not imported"));
        let object = annotated
            .objects
            .iter()
            .find(|a| {
                a.box_original
                    .iter()
                    .zip(&b)
                    .all(|(x, y)| (x - y).abs() < 1e-6)
            })
            .unwrap_or_else(|| panic!("{frame_id}: no object with box {b:?}"));
        let frame = &s.session.frames[annotated.index as usize];
        let ar = frame.ar_frame(&s.session.intrinsics).expect("frame");
        let upright = UprightView::identity(&ar);
        let det = [Detection {
            bbox: BBox::new(b[0], b[1], b[2], b[3]).expect("box"),
            label: Category::from_name("bed").expect("bed"),
            p_l: 1.0,
        }];
        let gt_h = o["gt_size"][2].as_f64().expect("gt_size[2]");
        let gt_w = num(o, &["gt_apparent_width"]);
        for (estimator, h_key, w_key) in [
            (
                SizeEstimator::Paper,
                "h_ratio_design",
                "w_ratio_apparent_design",
            ),
            (SizeEstimator::Depth, "h_ratio", "w_ratio_apparent"),
        ] {
            let mut filter = PaperScaleFilter::new(
                ScaleDb::shipped(),
                ScaleFilterConfig {
                    size_estimator: estimator,
                    apply_penalty: false,
                    ..ScaleFilterConfig::default()
                },
            )
            .expect("config");
            let mut out = Vec::new();
            filter
                .assess(&ScaleContext::new(&ar, &upright), &det, &mut out)
                .expect("assess");
            let [w, h] = out[0].geometry.expect("points in the box").size_m;
            let (want_h, want_w) = (num(o, &["est_all", h_key]), num(o, &["est_all", w_key]));
            // Within 0.5 %: the largest deviations seen are 0.03 % on SUN RGB-D and 0.15 % on
            // ScanNet (not traced; a few points on the box border or the check's float32
            // arithmetic are the likely cause).
            assert!(
                (h / gt_h - want_h).abs() < 5e-3 * want_h.max(0.1),
                "{frame_id} {} {estimator}: height ratio {} vs {want_h}",
                object.name,
                h / gt_h
            );
            assert!(
                (w / gt_w - want_w).abs() < 5e-3 * want_w.max(0.1),
                "{frame_id} {} {estimator}: width ratio {} vs {want_w}",
                object.name,
                w / gt_w
            );
            // The annotation's truth is the README's (to its rounding).
            assert!((object.true_width_m - gt_w).abs() < 1e-4);
        }
        checked += 1;
    }
    assert_eq!(checked, 42);
}

#[test]
fn the_study_reports_every_cell_of_the_promised_schema() {
    let config = StudyConfig {
        trials: 10,
        ..StudyConfig::default()
    };
    let result = study::run(sessions(), &config, &ScaleDb::shipped()).expect("study");
    let json = result.to_json();
    for (dataset, n_all, n_untruncated) in [("sunrgbd", 19, 15), ("scannet", 23, 6)] {
        for estimator in ["paper", "depth", "gravity"] {
            for geometry in ["all_points", "100", "300", "1000", "depth_map"] {
                for subset in ["all", "untruncated"] {
                    let s = &json[dataset][estimator][geometry][subset];
                    for key in [
                        "n",
                        "height_median",
                        "height_iqr",
                        "width_median",
                        "width_iqr",
                        "few_points_fraction",
                        "in_db_fraction",
                    ] {
                        assert!(
                            s.get(key).is_some(),
                            "{dataset}.{estimator}.{geometry}.{subset} lacks {key}: {s}"
                        );
                    }
                    let q = s["height_iqr"].as_array().expect("iqr pair");
                    let (q1, med, q3) = (
                        q[0].as_f64().expect("q1"),
                        s["height_median"].as_f64().expect("median"),
                        q[1].as_f64().expect("q3"),
                    );
                    assert!(q1 <= med && med <= q3, "{dataset} {estimator} {geometry}");
                }
                // Every object is measured once with all points or the depth map.
                if geometry == "all_points" || geometry == "depth_map" {
                    let all = &json[dataset][estimator][geometry];
                    assert_eq!(all["all"]["n"], n_all, "{dataset} {estimator} {geometry}");
                    assert_eq!(all["untruncated"]["n"], n_untruncated);
                    assert_eq!(all["all"]["few_points_fraction"], 0.0);
                }
            }
            // Sparser clouds leave more boxes without 3 points.
            let few = |g: &str| {
                json[dataset][estimator][g]["all"]["few_points_fraction"]
                    .as_f64()
                    .expect("fraction")
            };
            assert!(few("100") >= few("300") && few("300") >= few("1000"));
            assert!(few("100") > 0.05, "{dataset}: 100 points leave boxes empty");
        }
    }
    // The beds, TV, couch and tables of these frames are inside the shipped database.
    assert_eq!(
        json["sunrgbd"]["paper"]["all_points"]["all"]["in_db_fraction"],
        1.0
    );
    // Deterministic: the same seed gives the same numbers.
    let again = study::run(sessions(), &config, &ScaleDb::shipped()).expect("study");
    assert_eq!(again.to_json(), json);
    let table = result.table();
    assert!(table.contains("sunrgbd (untruncated)") && table.contains("gravity"));
}

#[test]
fn a_folder_without_sessions_is_a_clear_error() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let err = study::load_sessions(tmp.path()).unwrap_err().to_string();
    assert!(err.contains("no session folder"), "{err}");
}
