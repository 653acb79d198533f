//! The capacity policy (`MapCapacity::Bounded`, spec §5.3 *Capacity*): a bounded map stays
//! within its budget by evicting the least recently seen superpoints, equals a brute-force
//! reference of the policy bit for bit, and is the unbounded map exactly while its budget is
//! never exceeded.

mod common;

use ardet_core::{Geometry, MapContext, MapObservation};
use ardet_map::{MAX_SUPERPOINTS, MapCapacity, MapConfig, MapError, OnlineSemanticMap};
use common::*;
use nalgebra::Point3;
use proptest::prelude::*;

fn observation(label: usize, p_l: f64, loc: Point3<f64>) -> MapObservation {
    MapObservation {
        label: category(label),
        p_l,
        geometry: Some(Geometry {
            loc,
            distance_m: 0.0,
            size_m: [0.5, 0.5],
            n_points: 10,
        }),
    }
}

/// A corridor: each frame the camera sees `per_frame` new chairs 2 m ahead of it, in a line
/// along +x, 1.5 m apart (a chair's maxScale is 1.3 m: each chair is a new superpoint and
/// updates no other), and nothing it saw before.
fn corridor(frames: usize, per_frame: usize) -> Vec<Frame> {
    (0..frames)
        .map(|f| {
            let first = (f * per_frame) as f64 * 1.5;
            let observations = (0..per_frame)
                .map(|j| observation(0, 0.7, Point3::new(first + 1.5 * j as f64, 0.0, 2.0)))
                .collect();
            Frame {
                camera: Point3::new(first, 0.0, 0.0),
                observations,
            }
        })
        .collect()
}

#[test]
fn a_corridor_stays_within_500_superpoints_and_keeps_the_most_recent() {
    let frames = corridor(3000, 3);
    let mut bounded = new_bounded_map(2.0, 500);
    let mut unbounded = new_map(2.0);
    let mut p_bounded = Vec::new();
    let mut p_unbounded = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        bounded
            .observe_frame(&f.ctx(i), &f.observations, &mut p_bounded)
            .unwrap();
        unbounded
            .observe_frame(&f.ctx(i), &f.observations, &mut p_unbounded)
            .unwrap();
        assert!(
            bounded.len() <= 500,
            "frame {i}: {} superpoints",
            bounded.len()
        );
    }
    // Every detection is of a new place: forgetting the old ones changes no p_map.
    assert_eq!(unbounded.len(), 9000);
    assert_eq!(p_bounded, p_unbounded);
    assert_eq!(bounded.len(), 500);
    // The 500 kept are the 500 created last, in creation order, with their ids.
    let kept: Vec<_> = bounded.snapshot().collect();
    let last: Vec<_> = unbounded.snapshot().skip(8500).collect();
    assert_eq!(kept, last);
    assert_eq!(kept[0].index, 8500);
    assert_eq!(kept[499].index, 8999);
    assert_eq!(kept[0].last_seen, 2833);
    assert!(bounded.superpoint(8499).is_none());
    assert_eq!(bounded.superpoint(8500), Some(kept[0]));
    assert_eq!(bounded.superpoint(8999), Some(kept[499]));
}

#[test]
fn superpoints_seen_again_are_kept_and_the_least_recently_seen_go() {
    // A room corner seen every frame, plus a corridor of new chairs: the corner survives.
    let corner = Point3::new(-5.0, 0.0, 2.0);
    let mut map = new_bounded_map(2.0, 10);
    let mut p = Vec::new();
    for (i, mut f) in corridor(200, 2).into_iter().enumerate() {
        if i % 3 == 0 {
            f.observations.push(observation(1, 0.9, corner));
        }
        map.observe_frame(&f.ctx(i), &f.observations, &mut p)
            .unwrap();
        assert!(map.len() <= 10);
    }
    let snapshot: Vec<_> = map.snapshot().collect();
    assert_eq!(snapshot.len(), 10);
    // The corner is the oldest superpoint (id 0) and still there, last seen at frame 198.
    assert_eq!(snapshot[0].index, 0);
    assert_eq!(snapshot[0].loc, corner);
    assert_eq!(snapshot[0].last_seen, 198);
    // The other 9 are the 9 most recent chairs.
    assert!(
        snapshot[1..].iter().all(|sp| sp.last_seen >= 195),
        "{snapshot:?}"
    );
    assert_eq!(snapshot[9].last_seen, 199);
}

#[test]
fn an_evicted_place_gets_a_new_superpoint_when_seen_again() {
    let here = Point3::new(0.0, 0.0, 2.0);
    let there = Point3::new(10.0, 0.0, 2.0);
    let camera = Point3::origin();
    let mut map = new_bounded_map(2.0, 1);
    let mut p = Vec::new();
    let mut frame = |map: &mut OnlineSemanticMap, i: u64, loc| {
        p.clear();
        map.observe_frame(
            &MapContext::new(i, camera),
            &[observation(0, 0.8, loc)],
            &mut p,
        )
        .unwrap();
        p[0]
    };
    let first = frame(&mut map, 0, here);
    let again = frame(&mut map, 1, here);
    assert!(again > first, "seen twice: rewarded");
    frame(&mut map, 2, there);
    // Budget 1: `here` (last seen at frame 1) made room for `there`.
    assert_eq!(map.len(), 1);
    assert!(map.superpoint(0).is_none());
    assert_eq!(map.superpoint(1).map(|sp| sp.loc), Some(there));
    // `here` again: nothing within reach, so a first sighting, scored as such.
    let back = frame(&mut map, 3, here);
    assert_eq!(back.to_bits(), first.to_bits());
    let sp = map.snapshot().next().unwrap();
    assert_eq!((sp.index, sp.loc, sp.last_seen), (2, here, 3));
    assert_eq!(sp.views.len(), 1);
    assert_eq!(sp.top_score, 0.8);
}

#[test]
fn ties_in_last_seen_evict_the_oldest_first() {
    // One frame creates four superpoints: all last seen now, so the two created first go.
    let mut map = new_bounded_map(2.0, 2);
    let observations: Vec<_> = (0..4)
        .map(|j| {
            observation(
                0,
                0.9 - 0.1 * j as f64,
                Point3::new(5.0 * j as f64, 0.0, 2.0),
            )
        })
        .collect();
    let mut p = Vec::new();
    map.observe_frame(&MapContext::new(7, Point3::origin()), &observations, &mut p)
        .unwrap();
    let kept: Vec<_> = map.snapshot().map(|sp| (sp.index, sp.last_seen)).collect();
    assert_eq!(kept, [(2, 7), (3, 7)]);
    // Processing order is descending p_l: ids follow it.
    assert_eq!(map.superpoint(3).unwrap().loc, Point3::new(15.0, 0.0, 2.0));
}

#[test]
fn a_restarted_frame_numbering_still_counts_as_recent() {
    // Frames 100.. then, without `clear`, a new session from 0: the clock stays at its high
    // mark, so the new session's superpoints are the most recent ones.
    let mut map = new_bounded_map(2.0, 3);
    let mut p = Vec::new();
    for (i, f) in corridor(3, 1).iter().enumerate() {
        map.observe_frame(&f.ctx(100 + i), &f.observations, &mut p)
            .unwrap();
    }
    let far = observation(0, 0.8, Point3::new(-50.0, 0.0, 2.0));
    map.observe_frame(&MapContext::new(0, Point3::origin()), &[far], &mut p)
        .unwrap();
    assert_eq!(map.latest_frame(), 102);
    let ids: Vec<_> = map.snapshot().map(|sp| (sp.index, sp.last_seen)).collect();
    assert_eq!(ids, [(1, 101), (2, 102), (3, 102)]);
}

#[test]
fn budgets_out_of_range_are_refused() {
    for max_superpoints in [0, MAX_SUPERPOINTS + 1, usize::MAX] {
        let config = MapConfig {
            capacity: MapCapacity::Bounded { max_superpoints },
            ..MapConfig::with_scales(table())
        };
        let err = OnlineSemanticMap::new(config).unwrap_err();
        assert!(
            matches!(&err, MapError::InvalidConfig { field, .. } if field == "capacity.max_superpoints"),
            "{max_superpoints}: {err}"
        );
    }
    for max_superpoints in [1, MAX_SUPERPOINTS] {
        let config = MapConfig {
            capacity: MapCapacity::Bounded { max_superpoints },
            ..MapConfig::with_scales(table())
        };
        OnlineSemanticMap::new(config).unwrap();
    }
    assert_eq!(MapConfig::default().capacity, MapCapacity::Unbounded);
}

/// Feeds `frames` to the map and to the brute-force reference of the policy; checks every
/// p_map, every superpoint and every `(id, last_seen)` after every frame.
fn check_against_reference(frames: &[Frame], max_superpoints: usize) -> Result<(), TestCaseError> {
    for cell in [0.25, 1.0, 3.0] {
        let mut map = new_bounded_map(cell, max_superpoints);
        let mut reference = BruteForceMap::bounded(table(), max_superpoints);
        let mut p = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            p.clear();
            map.observe_frame(&f.ctx(i), &f.observations, &mut p)
                .expect("observe");
            let expected = reference.observe(f);
            let p_bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(
                p_bits(&p),
                p_bits(&expected),
                "p_map, frame {}, cell {}",
                i,
                cell
            );
            prop_assert_eq!(ids(&map), ref_ids(&reference), "ids, frame {}", i);
            prop_assert_eq!(bits(&map), ref_bits(&reference), "superpoints, frame {}", i);
            prop_assert!(map.len() <= max_superpoints);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Small budgets evict nearly every frame: tombstones, compactions and stale heap keys are
    /// all exercised.
    #[test]
    fn a_bounded_map_equals_the_brute_force_policy(frames in stream(40), max in 1usize..12) {
        check_against_reference(&frames, max)?;
    }

    /// A budget that is never exceeded (here: as large as the unbounded map ever gets, or
    /// larger) changes nothing: same p_map, same superpoints, same ids, same bytes but for the
    /// capacity field.
    #[test]
    fn a_bounded_map_within_its_budget_is_the_unbounded_map(frames in stream(30), slack in 0usize..3) {
        let mut unbounded = new_map(1.0);
        let p_unbounded = run(&mut unbounded, &frames);
        let budget = unbounded.len().max(1) + slack;
        let mut bounded = new_bounded_map(1.0, budget);
        prop_assert_eq!(run(&mut bounded, &frames), p_unbounded);
        prop_assert_eq!(bits(&bounded), bits(&unbounded));
        prop_assert_eq!(ids(&bounded), ids(&unbounded));
        prop_assert_eq!(bounded.latest_frame(), unbounded.latest_frame());
        let config = MapConfig { capacity: MapCapacity::Unbounded, ..bounded.config().clone() };
        prop_assert_eq!(&config, unbounded.config());
    }

    /// Same frames, same map (bit for bit, ids included), whatever the cell size; and a
    /// bounded map saved mid-stream and loaded continues exactly as the original.
    #[test]
    fn bounded_maps_are_deterministic_and_survive_save_and_load(
        frames in stream(30),
        more in stream(20),
        max in 1usize..8,
        cell in 0.1..4.0f64,
    ) {
        let mut a = new_bounded_map(1.0, max);
        let mut b = new_bounded_map(cell, max);
        prop_assert_eq!(run(&mut a, &frames), run(&mut b, &frames));
        prop_assert_eq!(bits(&a), bits(&b));
        prop_assert_eq!(ids(&a), ids(&b));
        let mut bytes = Vec::new();
        a.save(&mut bytes).unwrap();
        let mut loaded = OnlineSemanticMap::load(bytes.as_slice()).unwrap();
        prop_assert!(loaded == a);
        // Frame indices continue where `frames` stopped.
        let offset = frames.len();
        let mut p_loaded = Vec::new();
        let mut p_a = Vec::new();
        for (i, f) in more.iter().enumerate() {
            loaded.observe_frame(&f.ctx(offset + i), &f.observations, &mut p_loaded).unwrap();
            a.observe_frame(&f.ctx(offset + i), &f.observations, &mut p_a).unwrap();
        }
        prop_assert_eq!(
            p_loaded.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
            p_a.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
        );
        prop_assert!(loaded == a);
        prop_assert_eq!(ids(&loaded), ids(&a));
    }
}

#[test]
fn long_bounded_streams_equal_the_brute_force_policy() {
    for (seed, max) in [(0, 5), (1, 20), (2, 40)] {
        check_against_reference(&long_stream(seed, 300), max).unwrap();
    }
}
