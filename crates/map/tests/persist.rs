//! Save/load: exact round trip; truncated, extended or corrupt files are errors, never panics.

mod common;

use ardet_map::persist::{FORMAT_VERSION, MAGIC};
use ardet_map::{MapError, OnlineSemanticMap};
use common::*;
use proptest::prelude::*;

#[allow(clippy::unwrap_used)] // test helper
fn saved(map: &OnlineSemanticMap) -> Vec<u8> {
    let mut buf = Vec::new();
    map.save(&mut buf).unwrap();
    buf
}

fn small_map() -> OnlineSemanticMap {
    let mut map = new_map(0.7);
    run(&mut map, &long_stream(11, 6));
    assert!(map.len() >= 2);
    map
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Every f64 comes back bit for bit, and the loaded map continues exactly as the original.
    #[test]
    fn round_trip_is_exact(frames in stream(25), more in stream(10), cell in 0.1..3.0f64) {
        let mut map = new_map(cell);
        run(&mut map, &frames);
        let bytes = saved(&map);
        let mut loaded = OnlineSemanticMap::load(bytes.as_slice()).unwrap();
        prop_assert_eq!(bits(&loaded), bits(&map));
        prop_assert_eq!(loaded.config().cell_size_m.to_bits(), cell.to_bits());
        prop_assert!(loaded == map);
        prop_assert_eq!(saved(&loaded), bytes);
        prop_assert_eq!(run(&mut loaded, &more), run(&mut map, &more));
        prop_assert_eq!(bits(&loaded), bits(&map));
    }
}

#[test]
fn empty_map_round_trips() {
    let map = new_map(1.0);
    let loaded = OnlineSemanticMap::load(saved(&map).as_slice()).unwrap();
    assert!(loaded.is_empty());
    assert_eq!(loaded.config(), map.config());
}

#[test]
fn header_is_magic_then_version() {
    let bytes = saved(&small_map());
    assert_eq!(&bytes[..8], MAGIC);
    assert_eq!(bytes[8..12], FORMAT_VERSION.to_le_bytes());
    let payload_len = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    assert_eq!(payload_len as usize, bytes.len() - 24);
}

#[test]
fn truncation_at_every_offset_is_an_error() {
    let bytes = saved(&small_map());
    for cut in 0..bytes.len() {
        let err = OnlineSemanticMap::load(&bytes[..cut]).unwrap_err();
        match (cut, &err) {
            (0, MapError::NotAMapFile { .. }) => {}
            (_, MapError::Truncated { found_bytes, .. }) => assert_eq!(*found_bytes, cut as u64),
            _ => panic!("cut at {cut}: unexpected {err}"),
        }
    }
}

#[test]
fn every_flipped_byte_is_detected() {
    let bytes = saved(&small_map());
    for i in 0..bytes.len() {
        for mask in [0x01u8, 0x80, 0xFF] {
            let mut bad = bytes.clone();
            bad[i] ^= mask;
            let err = OnlineSemanticMap::load(bad.as_slice()).unwrap_err();
            let expected = match i {
                0..8 => matches!(err, MapError::NotAMapFile { .. }),
                8..12 => matches!(err, MapError::UnsupportedVersion { .. }),
                // A changed length announces more bytes (truncated) or fewer (trailing data), or
                // an intact length whose checksum then fails.
                12..20 => matches!(
                    err,
                    MapError::Truncated { .. } | MapError::TrailingData { .. }
                ),
                _ => matches!(err, MapError::ChecksumMismatch { .. }),
            };
            assert!(expected, "byte {i} ^ {mask:#04x}: {err}");
        }
    }
}

#[test]
fn trailing_data_is_an_error() {
    let mut bytes = saved(&small_map());
    bytes.push(0);
    let err = OnlineSemanticMap::load(bytes.as_slice()).unwrap_err();
    assert!(matches!(err, MapError::TrailingData { .. }), "{err}");
}

#[test]
fn other_versions_are_refused() {
    let mut bytes = saved(&small_map());
    bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let err = OnlineSemanticMap::load(bytes.as_slice()).unwrap_err();
    assert!(err.to_string().contains("version 2"), "{err}");
}

/// A file with a valid checksum but invalid contents (as another writer could produce) is
/// `Corrupt`, not a panic.
#[test]
fn consistent_checksum_with_invalid_contents_is_corrupt() {
    fn with_crc(mut bytes: Vec<u8>) -> Vec<u8> {
        // Recompute CRC-32 (IEEE) over everything but the last 4 bytes.
        let n = bytes.len() - 4;
        let mut c = 0xFFFF_FFFFu32;
        for &b in &bytes[..n] {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        bytes[n..].copy_from_slice(&(c ^ 0xFFFF_FFFF).to_le_bytes());
        bytes
    }
    let bytes = saved(&small_map());
    assert!(OnlineSemanticMap::load(with_crc(bytes.clone()).as_slice()).is_ok());
    // k_s = NaN (first payload field).
    let mut bad = bytes.clone();
    bad[20..28].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
    let err = OnlineSemanticMap::load(with_crc(bad).as_slice()).unwrap_err();
    assert!(matches!(err, MapError::Corrupt { offset: 20, .. }), "{err}");
    // Every payload byte set to 0xFF in turn, checksum fixed: an error or a valid map, never a
    // panic.
    let mut errors = 0;
    for i in 20..bytes.len() - 4 {
        let mut bad = bytes.clone();
        bad[i] = 0xFF;
        if OnlineSemanticMap::load(with_crc(bad).as_slice()).is_err() {
            errors += 1;
        }
    }
    assert!(errors > 0);
}

#[test]
fn path_helpers_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let path = dir.join("session.map");
    let map = small_map();
    map.save_to_path(&path).unwrap();
    let loaded = OnlineSemanticMap::load_from_path(&path).unwrap();
    assert_eq!(bits(&loaded), bits(&map));

    let missing = dir.join("missing.map");
    let err = OnlineSemanticMap::load_from_path(&missing).unwrap_err();
    assert!(err.to_string().contains("missing.map"), "{err}");

    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = OnlineSemanticMap::load_from_path(&path).unwrap_err();
    assert!(err.to_string().contains("session.map"), "{err}");
    assert!(err.to_string().contains("truncated"), "{err}");
}
