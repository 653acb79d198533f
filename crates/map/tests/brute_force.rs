//! The indexed map gives bit-identical results to a brute-force scan, at any cell size.

mod common;

use common::*;
use proptest::prelude::*;

/// Cell sizes from far below the radii (the index falls back to a scan) to far above.
const CELLS: [f64; 5] = [0.03, 0.25, 1.0, 3.0, 50.0];

fn check(frames: &[Frame]) {
    let mut reference = BruteForceMap::new(table());
    let expected: Vec<u64> = frames
        .iter()
        .flat_map(|f| reference.observe(f))
        .map(|p| p.to_bits())
        .collect();
    for cell in CELLS {
        let mut map = new_map(cell);
        assert_eq!(
            run(&mut map, frames),
            expected,
            "p_map differs, cell {cell}"
        );
        assert_eq!(
            bits(&map),
            ref_bits(&reference),
            "superpoints differ, cell {cell}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn indexed_map_equals_brute_force(frames in stream(30)) {
        check(&frames);
    }
}

#[test]
fn long_streams_equal_brute_force() {
    for seed in 0..4 {
        let frames = long_stream(seed, 400);
        check(&frames);
    }
    // The streams exercise merging: far fewer superpoints than observations.
    let mut map = new_map(1.0);
    let frames = long_stream(7, 400);
    run(&mut map, &frames);
    let n_obs: usize = frames.iter().map(|f| f.observations.len()).sum();
    assert!(
        map.len() > 10 && map.len() * 4 < n_obs,
        "{} sps, {n_obs} obs",
        map.len()
    );
}
