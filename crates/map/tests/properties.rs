//! Invariants of the map over arbitrary streams.

mod common;

use common::*;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Eq. 8: p_map ∈ [0.5, 1) for every detection of every stream.
    #[test]
    fn p_map_is_at_least_one_half_and_below_one(frames in stream(40)) {
        let mut map = new_map(1.0);
        for p in run(&mut map, &frames).into_iter().map(f64::from_bits) {
            prop_assert!((0.5..1.0).contains(&p), "p_map = {p}");
        }
    }

    /// Same stream, same bytes: p_map and every superpoint, whatever the index's cell size.
    #[test]
    fn results_are_deterministic(frames in stream(30), cell in 0.1..4.0f64) {
        let mut a = new_map(1.0);
        let mut b = new_map(cell);
        prop_assert_eq!(run(&mut a, &frames), run(&mut b, &frames));
        prop_assert_eq!(bits(&a), bits(&b));
    }
}

/// Long sessions drive scores far apart, where the logistic of Eq. 8 would round to 1.
#[test]
fn p_map_stays_below_one_in_long_sessions() {
    let mut map = new_map(1.0);
    let frames = long_stream(3, 2000);
    let p: Vec<f64> = run(&mut map, &frames)
        .into_iter()
        .map(f64::from_bits)
        .collect();
    assert!(p.iter().all(|p| (0.5..1.0).contains(p)));
    assert!(
        p.contains(&ardet_map::equations::P_MAP_MAX),
        "the stream should reach the f64 ceiling"
    );
}
