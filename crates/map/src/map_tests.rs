//! Hand-computed tests of Alg. 1 / spec §5.3, one behaviour each.

use ardet_core::{Geometry, ScaleTable};

use super::*;

fn chair() -> Category {
    Category::from_name("chair").unwrap()
}

fn couch() -> Category {
    Category::from_name("couch").unwrap()
}

/// chair: minScale 0.5, maxScale 2.0; couch: minScale 0.25, maxScale 3.0.
fn table() -> ScaleTable {
    let mut t = ScaleTable::new();
    t.insert(chair(), ScaleRange::new([0.5, 1.0], [0.6, 2.0]).unwrap());
    t.insert(couch(), ScaleRange::new([0.25, 3.0], [0.4, 1.0]).unwrap());
    t
}

fn map() -> OnlineSemanticMap {
    OnlineSemanticMap::new(MapConfig::with_scales(table())).unwrap()
}

fn obs(label: Category, p_l: f64, loc: [f64; 3]) -> MapObservation {
    MapObservation {
        label,
        p_l,
        geometry: Some(Geometry {
            loc: Point3::from(loc),
            distance_m: f64::NAN, // unused by the map
            size_m: [0.5, 0.5],
            n_points: 5,
        }),
    }
}

fn no_geometry(label: Category, p_l: f64) -> MapObservation {
    MapObservation {
        label,
        p_l,
        geometry: None,
    }
}

/// Runs one frame seen from `camera`; returns its p_map.
fn frame(
    map: &mut OnlineSemanticMap,
    camera: [f64; 3],
    observations: &[MapObservation],
) -> Vec<f64> {
    let mut p = Vec::new();
    map.observe_frame(
        &MapContext::new(0, Point3::from(camera)),
        observations,
        &mut p,
    )
    .unwrap();
    assert_eq!(p.len(), observations.len());
    p
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn score(map: &OnlineSemanticMap, sp: usize, label: Category) -> Option<f64> {
    let view = map.superpoint(sp).unwrap();
    view.scores
        .iter()
        .find(|(c, _)| *c == label)
        .map(|(_, s)| *s)
}

const LOC: [f64; 3] = [0.0, 0.0, 2.0];

#[test]
fn empty_map_creates_a_superpoint_with_v_diff_180_and_s_diff_infinite() {
    let mut m = map();
    assert!(m.is_empty());
    let p = frame(&mut m, [0.0, 0.0, 0.0], &[obs(chair(), 0.8, LOC)]);
    // S_in empty: v_diff = 180 → w_v = 1; s_diff = ∞ → w_s = 1; E_in = (1 + 1)/2 · 0.8.
    assert_eq!(m.len(), 1);
    let sp = m.superpoint(0).unwrap();
    assert_eq!(sp.loc, Point3::from(LOC));
    assert_eq!(sp.scores, &[(chair(), 0.8)]);
    assert_eq!(sp.views, &[Vector3::new(0.0, 0.0, 1.0)]);
    assert_eq!(sp.scales, &[1]); // d = 2 → s = round(log2 2) = 1
    assert_eq!((sp.top_label, sp.top_score), (chair(), 0.8));
    // S_update = {new sp}: E_l = 0.8, E_o = 0.
    assert_eq!(p, vec![sigmoid(0.8)]);
}

#[test]
fn same_detection_twice_from_the_same_view_only_rewards() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    let p = frame(&mut m, [0.0; 3], &[obs(chair(), 0.6, LOC)]);
    // v_diff = 0 → w_v = 0; s_diff = 0 → w_s = 0; E_in = 0; D = 0 ≤ minScale: += 0 + 1.
    assert_eq!(m.len(), 1);
    assert_eq!(score(&m, 0, chair()), Some(1.8));
    let sp = m.superpoint(0).unwrap();
    assert_eq!(sp.views.len(), 1, "v_diff < 45: no view appended");
    assert_eq!(sp.scales.len(), 1, "s_diff < 1: no scale appended");
    assert_eq!(p, vec![sigmoid(1.8)]);
}

#[test]
fn v_diff_exactly_45_gives_w_v_0_and_appends_the_view() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    // From (−2, 0, 0): loc − c = (2, 0, 2), v_in = (1, 0, 1)/√2, exactly 45° from (0, 0, 1).
    // d = √8, log2 d = 1.5 exactly → s_in = 2 (half away from zero); s_diff = |2 − 1| = 1.
    let p = frame(&mut m, [-2.0, 0.0, 0.0], &[obs(chair(), 0.5, LOC)]);
    // w_v = (45 − 45)/45 = 0; w_s = 0.2 · 1; E_in = (0 + 0.2)/2 · 0.5 = 0.05; reward +1.
    let e_in = (0.0 + 0.2 * 1.0) / 2.0 * 0.5;
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
    let sp = m.superpoint(0).unwrap();
    let d = 8f64.sqrt();
    assert_eq!(
        sp.views,
        &[Vector3::z(), Vector3::new(2.0 / d, 0.0, 2.0 / d)]
    );
    assert_eq!(sp.scales, &[1, 2], "s_diff = 1 ≥ 1: s_in appended");
    assert_eq!(p, vec![sigmoid(0.8 + (e_in + 1.0))]);
}

#[test]
fn v_diff_exactly_90_gives_w_v_1() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    // From (2, 0, 2): v_in = (−1, 0, 0), 90° from (0, 0, 1); d = 2 → s_in = 1, s_diff = 0.
    let p = frame(&mut m, [2.0, 0.0, 2.0], &[obs(chair(), 0.6, LOC)]);
    let e_in = (1.0 + 0.0) / 2.0 * 0.6; // w_v = (90 − 45)/45 = 1, w_s = 0
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
    let sp = m.superpoint(0).unwrap();
    assert_eq!(sp.views.len(), 2);
    assert_eq!(sp.scales, &[1], "s_diff = 0: no scale appended");
    assert_eq!(p, vec![sigmoid(0.8 + (e_in + 1.0))]);
}

#[test]
fn v_diff_between_45_and_90_is_linear() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    // Camera 2 m from loc, 60° away from the first view: w_v = (60 − 45)/45; d = 2, s_diff = 0.
    let (s, c) = 60f64.to_radians().sin_cos();
    let cam = [-2.0 * s, 0.0, 2.0 - 2.0 * c];
    frame(&mut m, cam, &[obs(chair(), 1.0, LOC)]);
    let v_diff = angle_rad(&Vector3::z(), &m.superpoint(0).unwrap().views[1]).to_degrees();
    assert!((v_diff - 60.0).abs() < 1e-12);
    let e_in = ((v_diff - 45.0) / 45.0 + 0.0) / 2.0 * 1.0; // d = 2: s_diff = 0
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
}

#[test]
fn s_diff_of_5_or_more_gives_w_s_1() {
    for (camera_z, s_in) in [(-30.0, 5), (-126.0, 7)] {
        let mut m = map();
        // d = 1 → s = 0.
        frame(&mut m, [0.0, 0.0, 1.0], &[obs(chair(), 0.8, LOC)]);
        assert_eq!(m.superpoint(0).unwrap().scales, &[0]);
        // Same direction (v_diff = 0, w_v = 0) from d = 32 (s = 5) or d = 128 (s = 7).
        let p = frame(&mut m, [0.0, 0.0, camera_z], &[obs(chair(), 0.6, LOC)]);
        let e_in = (0.0 + 1.0) / 2.0 * 0.6;
        assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
        assert_eq!(m.superpoint(0).unwrap().scales, &[0, s_in]);
        assert_eq!(p, vec![sigmoid(0.8 + (e_in + 1.0))]);
    }
}

#[test]
fn s_diff_below_5_scales_with_k_s() {
    let mut config = MapConfig::with_scales(table());
    config.k_s = 0.25;
    let mut m = OnlineSemanticMap::new(config).unwrap();
    frame(&mut m, [0.0, 0.0, 1.0], &[obs(chair(), 0.8, LOC)]); // s = 0
    frame(&mut m, [0.0, 0.0, -6.0], &[obs(chair(), 1.0, LOC)]); // d = 8: s = 3
    let e_in = (0.0 + 0.25 * 3.0) / 2.0 * 1.0;
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
}

#[test]
fn d_below_one_metre_gives_negative_scales() {
    let mut m = map();
    // d = 0.7: log2 0.7 = −0.515 → s = −1.
    frame(&mut m, [0.0, 0.0, 1.3], &[obs(chair(), 0.8, LOC)]);
    assert_eq!(m.superpoint(0).unwrap().scales, &[-1]);
    // d = 2^−1.5 (log2 exactly −1.5 in f64): a tie, rounded away from zero to −2; s_diff = 1.
    let d = 0.3535533905932738_f64;
    assert_eq!(d.log2(), -1.5);
    frame(&mut m, [0.0, 0.0, 2.0 - d], &[obs(chair(), 0.8, LOC)]);
    let sp = m.superpoint(0).unwrap();
    assert_eq!(sp.scales, &[-1, -2]);
    // Same direction: w_v = 0; w_s = 0.2; E_in = 0.1 · 0.8.
    let e_in = (0.0 + 0.2 * 1.0) / 2.0 * 0.8;
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (e_in + 1.0)));
}

#[test]
fn other_label_with_a_lower_score_gives_p_map_one_half() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    frame(&mut m, [2.0, 0.0, 2.0], &[obs(chair(), 0.6, LOC)]); // chair: 0.8 + 1.3 = 2.1
    // A couch at the same place from the first view: v_diff = 0, s_diff = 0, E_in = 0; couch
    // gets 0 + 0 + 1 (D = 0 ≤ its minScale 0.25). E_l = 1 < E_o = 2.1 → p_map = 0.5.
    let p = frame(&mut m, [0.0; 3], &[obs(couch(), 0.9, LOC)]);
    assert_eq!(p, vec![0.5]);
    assert_eq!(m.len(), 1);
    assert_eq!(score(&m, 0, couch()), Some(1.0));
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (0.3 + 1.0)));
    let sp = m.superpoint(0).unwrap();
    assert!(sp.scores[0].0.index() < sp.scores[1].0.index());
    assert_eq!((sp.top_label, sp.top_score), (chair(), 0.8 + (0.3 + 1.0)));
    // And the chair, seen again, is compared against the couch: E_l = 2.1 + 1, E_o = 1.
    let p = frame(&mut m, [0.0; 3], &[obs(chair(), 0.7, LOC)]);
    let e_l = 0.8 + (0.3 + 1.0) + (0.0 + 1.0);
    assert_eq!(p, vec![1.0 / (1.0 + (1.0_f64 - e_l).exp())]);
}

#[test]
fn reward_only_within_min_scale_and_new_superpoint_only_when_none_within_it() {
    let mut m = map();
    // Two chairs 1.5 m apart (beyond minScale 0.5 of each other: two superpoints).
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [0.0, 0.0, 2.0])]);
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [1.5, 0.0, 2.0])]);
    assert_eq!(m.len(), 2);
    // The second saw the first within maxScale 2.0: S_in = {sp0}, D = 1.5 > minScale → sp0 +=
    // E_in without reward. v_diff = angle((0,0,1), (1.5,0,2)/2.5) = atan2(0.6, 0.8) = 36.87° →
    // w_v = 0; d = 2.5: s = 1 = sp0's s → w_s = 0; E_in = 0. New sp1 scores {chair: 0}.
    assert_eq!(score(&m, 0, chair()), Some(0.8));
    assert_eq!(score(&m, 1, chair()), Some(0.0));
    // A detection exactly 0.5 m (= minScale, inclusive) from sp0 and 1.0 m from sp1.
    let p = frame(
        &mut m,
        [0.5, 0.0, -10.0],
        &[obs(chair(), 1.0, [0.5, 0.0, 2.0])],
    );
    // S_in = {sp0 (D = 0.5), sp1 (D = 1.0)}; v_in = (0, 0, 1): v_diff = 0 (sp0's view) → w_v = 0;
    // d = 12: s_in = round(3.585) = 4; s_diff = 4 − 1 = 3 → w_s = 0.6; E_in = 0.3.
    let e_in = (0.0 + 0.2 * 3.0) / 2.0 * 1.0;
    assert_eq!(
        score(&m, 0, chair()),
        Some(0.8 + (e_in + 1.0)),
        "D = minScale: rewarded"
    );
    assert_eq!(
        score(&m, 1, chair()),
        Some(0.0 + e_in),
        "D > minScale: no reward"
    );
    assert_eq!(m.len(), 2, "sp0 within minScale: no new superpoint");
    // s_diff = 3 ≥ 1: s_in appended to both; v_diff < 45: no view appended.
    assert_eq!(m.superpoint(0).unwrap().scales, &[1, 4]);
    assert_eq!(m.superpoint(1).unwrap().scales, &[1, 4]);
    assert_eq!(m.superpoint(1).unwrap().views.len(), 1);
    // S_update = {sp0}.
    assert_eq!(p, vec![sigmoid(0.8 + (e_in + 1.0))]);
}

#[test]
fn new_superpoint_when_s_in_has_members_but_none_within_min_scale() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(couch(), 0.9, [0.0, 0.0, 2.0])]);
    // A chair 1 m away: within chair's maxScale 2 (S_in = {sp0}), beyond its minScale 0.5.
    let p = frame(
        &mut m,
        [0.0, 0.0, 0.0],
        &[obs(chair(), 0.8, [0.0, 1.0, 2.0])],
    );
    assert_eq!(m.len(), 2);
    // v_diff = angle((0,0,1), (0,1,2)/√5) = 26.6° → w_v = 0; d = √5: s = round(1.16) = 1 = sp0's
    // → w_s = 0; E_in = 0. sp0 gets chair: 0 (no reward); sp1 = {chair: 0}.
    assert_eq!(score(&m, 0, chair()), Some(0.0));
    assert_eq!(score(&m, 0, couch()), Some(0.9));
    assert_eq!(score(&m, 1, chair()), Some(0.0));
    // S_update = {sp1} only (sp0 is 1 m away): E_l = 0 = E_o → 0.5.
    assert_eq!(p, vec![0.5]);
}

#[test]
fn v_diff_is_the_minimum_over_every_view_of_every_superpoint_in_s_in() {
    let mut m = map();
    // sp0 at (0,0,2) seen along +z; sp1 at (1.5,0,2) seen along +z from (1.5,0,0).
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [0.0, 0.0, 2.0])]);
    frame(
        &mut m,
        [1.5, 0.0, 0.0],
        &[obs(chair(), 0.8, [1.5, 0.0, 2.0])],
    );
    assert_eq!(m.len(), 2);
    // From (2.5,0,2) at loc (0.5,0,2): v_in = (−1,0,0), 90° from both views: w_v = 1.
    // d = 2: s = 1 (both sps have 1): w_s = 0. S_in = {sp0 (D 0.5), sp1 (D 1.0)}.
    frame(
        &mut m,
        [2.5, 0.0, 2.0],
        &[obs(chair(), 1.0, [0.5, 0.0, 2.0])],
    );
    assert_eq!(score(&m, 0, chair()), Some(0.8 + (0.5 + 1.0)));
    assert_eq!(score(&m, 1, chair()), Some(0.0 + 0.5));
    assert_eq!(m.superpoint(1).unwrap().views.len(), 2);
}

#[test]
fn no_geometry_bypasses_the_map() {
    let mut config = MapConfig::with_scales(table());
    config.no_geometry_p_map = 0.7;
    let mut m = OnlineSemanticMap::new(config).unwrap();
    let p = frame(
        &mut m,
        [0.0; 3],
        &[no_geometry(chair(), 0.9), obs(chair(), 0.8, LOC)],
    );
    assert_eq!(m.len(), 1);
    assert_eq!(p, vec![0.7, sigmoid(0.8)]);
    let p = frame(&mut m, [0.0; 3], &[no_geometry(couch(), 0.9)]);
    assert_eq!(p, vec![0.7]);
    assert_eq!(m.superpoint(0).unwrap().scores.len(), 1);
}

#[test]
fn frame_is_processed_in_descending_p_l_and_answered_in_input_order() {
    let mut m = map();
    // The couch (0.9) goes first: new sp, E_in = 0.9, p_map = σ(0.9). Then the chair (0.3):
    // same view and scale, E_in = 0, +1 reward → chair 1 vs couch 0.9 → σ(1 − 0.9).
    let p = frame(
        &mut m,
        [0.0; 3],
        &[obs(chair(), 0.3, LOC), obs(couch(), 0.9, LOC)],
    );
    assert_eq!(p, vec![1.0 / (1.0 + (0.9f64 - 1.0).exp()), sigmoid(0.9)]);
    // Ties keep input order: the first chair (0.5) creates the sp, the second is rewarded.
    let mut m = map();
    let p = frame(
        &mut m,
        [0.0; 3],
        &[obs(chair(), 0.5, LOC), obs(chair(), 0.5, LOC)],
    );
    assert_eq!(p, vec![sigmoid(0.5), sigmoid(1.5)]);
    // p_map is appended after what the buffer already held.
    let mut out = vec![42.0];
    m.observe_frame(
        &MapContext::new(1, Point3::origin()),
        &[no_geometry(chair(), 0.1)],
        &mut out,
    )
    .unwrap();
    assert_eq!(out, vec![42.0, 0.5]);
}

#[test]
fn invalid_frames_are_rejected_and_leave_the_map_unchanged() {
    let mut m = map();
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, LOC)]);
    let before = m.clone();
    let ctx = MapContext::new(1, Point3::origin());
    let tv = Category::from_name("tv").unwrap();
    let mut p = Vec::new();
    let cases: Vec<(Vec<MapObservation>, &str)> = vec![
        (vec![obs(chair(), 0.8, LOC), obs(tv, 0.5, LOC)], "\"tv\""),
        (vec![obs(chair(), 0.8, LOC), no_geometry(tv, 0.5)], "\"tv\""),
        (vec![obs(chair(), 1.5, LOC)], "observations[0].p_l"),
        (vec![obs(chair(), f64::NAN, LOC)], "observations[0].p_l"),
        (
            vec![
                obs(chair(), 0.5, LOC),
                obs(chair(), 0.5, [0.0, f64::INFINITY, 1.0]),
            ],
            "observations[1].geometry.loc.y",
        ),
        (vec![obs(chair(), 0.5, [0.0, 0.0, 0.0])], "camera centre"),
        // Beyond ±MAX_COORDINATE_M (issue 16: 1e29 m made the grid walk 2¹²⁸ cells; 1e200
        // overflowed the distance).
        (
            vec![obs(chair(), 0.5, [1e200, 0.0, 0.0])],
            "observations[0].geometry.loc.x = 1e200 is out of range",
        ),
        (
            vec![obs(chair(), 0.5, [0.0, 1e29, 0.0])],
            "observations[0].geometry.loc.y",
        ),
    ];
    for (observations, needle) in cases {
        let err = m.observe_frame(&ctx, &observations, &mut p).unwrap_err();
        assert!(err.to_string().contains(needle), "{err} lacks {needle}");
        assert!(p.is_empty());
        assert_eq!(m, before);
    }
    let bad_camera = MapContext::new(1, Point3::new(0.0, f64::NAN, 0.0));
    let err = m.observe_frame(&bad_camera, &[], &mut p).unwrap_err();
    assert!(err.to_string().contains("camera_center.y"), "{err}");
    // Through the trait, a stage error of the semantic map.
    let err = SemanticMap::observe(&mut m, &ctx, &[obs(tv, 0.5, LOC)], &mut p).unwrap_err();
    assert!(
        matches!(
            err,
            Error::Stage {
                stage: StageKind::SemanticMap,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("tv"));
}

#[test]
fn invalid_configs_are_rejected() {
    for (edit, field) in [
        (
            (|c: &mut MapConfig| c.k_s = -0.1) as fn(&mut MapConfig),
            "k_s",
        ),
        (|c| c.k_s = f64::NAN, "k_s"),
        (|c| c.no_geometry_p_map = 1.5, "no_geometry_p_map"),
        (|c| c.cell_size_m = 0.0, "cell_size_m"),
        (|c| c.cell_size_m = f64::INFINITY, "cell_size_m"),
    ] {
        let mut config = MapConfig::with_scales(table());
        edit(&mut config);
        let err = OnlineSemanticMap::new(config).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
    }
}

#[test]
fn snapshot_lists_every_superpoint_in_creation_order() {
    let mut m = map();
    frame(
        &mut m,
        [0.0; 3],
        &[
            obs(chair(), 0.8, [0.0, 0.0, 2.0]),
            obs(couch(), 0.6, [5.0, 0.0, 2.0]),
        ],
    );
    let snap: Vec<_> = m.snapshot().collect();
    assert_eq!(snap.len(), 2);
    assert_eq!(snap[0].index, 0);
    assert_eq!(snap[0].top_label, chair());
    assert_eq!(snap[1].top_label, couch());
    assert_eq!(snap[1].top_score, 0.6);
    assert_eq!(snap[1].loc, Point3::new(5.0, 0.0, 2.0));
    m.clear();
    assert_eq!(m.snapshot().len(), 0);
}

#[test]
fn snapshot_top_label_ties_go_to_the_lowest_category_index() {
    let mut m = map();
    // Two labels at exactly 1.0: chair by its first sight (E_in = 1.0), couch by the reward of
    // a repeat from the same view (E_in = 0, +1).
    frame(&mut m, [0.0; 3], &[obs(chair(), 1.0, LOC)]); // chair 1.0
    frame(&mut m, [0.0; 3], &[obs(couch(), 0.3, LOC)]); // couch 0 + 1 = 1.0
    let sp = m.superpoint(0).unwrap();
    assert_eq!(score(&m, 0, couch()), Some(1.0));
    assert!(chair().index() < couch().index());
    assert_eq!((sp.top_label, sp.top_score), (chair(), 1.0));
}

fn bounded(max_superpoints: usize) -> OnlineSemanticMap {
    let config = MapConfig {
        capacity: MapCapacity::Bounded { max_superpoints },
        ..MapConfig::with_scales(table())
    };
    OnlineSemanticMap::new(config).unwrap()
}

/// Should the id counter reach `usize::MAX` (a 32-bit target after 2³² superpoints), the
/// superpoints are renumbered by position, in creation order, and everything still works.
#[test]
fn an_exhausted_id_counter_renumbers_in_creation_order() {
    let mut m = bounded(2);
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [0.0, 0.0, 2.0])]);
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [9.0, 0.0, 2.0])]);
    m.next_id = usize::MAX - 1;
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [18.0, 0.0, 2.0])]);
    assert_eq!(m.superpoint(usize::MAX - 1).unwrap().loc.x, 18.0);
    // The next new superpoint finds the counter at usize::MAX: ids become positions (the
    // evicted superpoint 0 is a tombstone at position 0).
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [27.0, 0.0, 2.0])]);
    let ids: Vec<_> = m.snapshot().map(|sp| (sp.index, sp.loc.x)).collect();
    assert_eq!(ids, [(2, 18.0), (3, 27.0)]);
    assert_eq!(m.next_id, 4);
    assert_eq!(m.superpoint(3).unwrap().loc.x, 27.0);
    // Seeing an old place again finds it under its new id.
    frame(&mut m, [0.0; 3], &[obs(chair(), 0.8, [18.0, 0.0, 2.0])]);
    assert_eq!(m.len(), 2);
    assert_eq!(m.superpoint(2).unwrap().scores[0].1, 0.8 + 1.0);
}

#[test]
fn an_evicted_superpoint_frees_its_lists_and_compaction_rebuilds_the_grid() {
    let mut m = bounded(1);
    for i in 0..200 {
        let x = 9.0 * (i % 100) as f64;
        frame(&mut m, [x, 0.0, 0.0], &[obs(chair(), 0.8, [x, 0.0, 2.0])]);
        assert_eq!(m.len(), 1);
        // Tombstones never outnumber max(live, 64).
        assert!(m.superpoints.len() <= 1 + 64, "{}", m.superpoints.len());
        assert!(
            m.superpoints
                .iter()
                .filter(|sp| !sp.alive)
                .all(|sp| sp.scores.as_slice().is_empty() && sp.views.as_slice().is_empty())
        );
    }
    // The second lap created new superpoints: every old one had been evicted.
    assert_eq!(m.snapshot().next().unwrap().index, 199);
    // The heap never holds much more than the live keys.
    assert!(m.recency.len() <= 2 * m.len() + 64 + 2);
}
