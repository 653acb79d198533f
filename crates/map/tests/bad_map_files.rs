//! Issue 16: map files whose checksum is right but whose numbers are absurd — a cell size of
//! 1e-300 m or 1e300 m, a scale bound of 3e19 m, a superpoint 1e29 m away — made the grid
//! query walk 2¹²⁸ cells (a hang). They are refused at load, naming what is wrong.

mod common;

use ardet_map::{MapError, OnlineSemanticMap};
use common::*;

const HEADER: usize = 20;
/// Payload offsets: k_s, no_geometry_p_map, cell_size_m, then the range count.
const CELL: usize = HEADER + 16;
const N_RANGES: usize = HEADER + 24;

/// `bytes` with the f64 at `offset` replaced and the checksum recomputed.
fn patched(bytes: &[u8], offset: usize, v: f64) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[offset..offset + 8].copy_from_slice(&v.to_le_bytes());
    let n = b.len() - 4;
    let crc = common::crc32(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
    b
}

fn saved_map() -> Vec<u8> {
    let mut map = new_map(0.7);
    run(&mut map, &long_stream(3, 6));
    assert!(!map.is_empty());
    let mut buf = Vec::new();
    map.save(&mut buf).expect("save");
    // The recomputed checksum of an unpatched file is the stored one.
    assert_eq!(patched(&buf, CELL, 0.7), buf);
    buf
}

fn corrupt(bytes: &[u8]) -> String {
    match OnlineSemanticMap::load(bytes) {
        Err(e @ MapError::Corrupt { .. }) => e.to_string(),
        other => panic!("expected a Corrupt error, got {other:?}"),
    }
}

#[test]
fn a_map_file_with_an_extreme_cell_size_is_refused_not_a_hang() {
    let bytes = saved_map();
    for cell in [1e-300, 1e-4, 1e5, 1e300, f64::MAX, 0.0, -1.0] {
        let err = corrupt(&patched(&bytes, CELL, cell));
        assert!(err.contains("cell_size_m"), "{cell}: {err}");
    }
    // The documented range's ends load.
    for cell in [1e-3, 1e4] {
        OnlineSemanticMap::load(patched(&bytes, CELL, cell).as_slice()).expect("in range");
    }
}

#[test]
fn a_map_file_with_a_scale_bound_of_3e19_m_is_refused_not_a_hang() {
    let bytes = saved_map();
    let n_ranges = u32::from_le_bytes(bytes[N_RANGES..N_RANGES + 4].try_into().expect("4"));
    assert!(n_ranges > 0);
    // The first range: category u8, then width_m[0], width_m[1], height_m[0], height_m[1].
    let width_max = N_RANGES + 4 + 1 + 8;
    let err = corrupt(&patched(&bytes, width_max, 3e19));
    assert!(err.contains("width_m[1]") && err.contains("1e4"), "{err}");
}

#[test]
fn a_map_file_with_a_superpoint_1e29_m_away_is_refused_not_a_hang() {
    let bytes = saved_map();
    let n_ranges = u32::from_le_bytes(bytes[N_RANGES..N_RANGES + 4].try_into().expect("4"));
    let first_loc = N_RANGES + 4 + 33 * n_ranges as usize + 8;
    for axis in 0..3 {
        let err = corrupt(&patched(&bytes, first_loc + 8 * axis, 1e29));
        assert!(
            err.contains("superpoint loc") && err.contains("MAX_COORDINATE_M"),
            "{err}"
        );
    }
}
