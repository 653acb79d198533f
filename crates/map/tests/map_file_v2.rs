//! Map file version 2 (spec §5.3.1): extension sections round-trip and are validated; the new
//! fields (ids, `last_seen`, capacity, frame clock) are checked at load; other versions are
//! refused naming what this build reads.

mod common;

use ardet_map::persist::{FORMAT_VERSION, OLDEST_FORMAT_VERSION};
use ardet_map::{MapCapacity, MapError, MapSection, OnlineSemanticMap};
use common::*;

/// `bytes` with the payload length and checksum recomputed (after a patch).
fn resealed(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 4;
    let payload_len = (n - 20) as u64;
    bytes[12..20].copy_from_slice(&payload_len.to_le_bytes());
    let crc = common::crc32(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

fn corrupt(bytes: &[u8]) -> String {
    match OnlineSemanticMap::load(bytes) {
        Err(e @ MapError::Corrupt { .. }) => e.to_string(),
        other => panic!("expected a Corrupt error, got {other:?}"),
    }
}

fn bounded_map() -> OnlineSemanticMap {
    let mut map = new_bounded_map(0.7, 5);
    run(&mut map, &long_stream(11, 30));
    assert_eq!(map.len(), 5);
    map
}

fn sections() -> Vec<MapSection> {
    vec![
        MapSection::new(*b"TRACKER1", (0..=255u8).cycle().take(3000).collect()),
        MapSection::new(*b"EMPTY\0\0\0", Vec::new()),
        MapSection::new([0xFF; 8], vec![7]),
    ]
}

fn saved(map: &OnlineSemanticMap, sections: &[MapSection]) -> Vec<u8> {
    let mut bytes = Vec::new();
    map.save_with_sections(&mut bytes, sections).expect("save");
    bytes
}

#[test]
fn sections_round_trip_in_order_under_the_one_checksum() {
    let map = bounded_map();
    let bytes = saved(&map, &sections());
    let (loaded, got) = OnlineSemanticMap::load_with_sections(bytes.as_slice()).unwrap();
    assert!(loaded == map);
    assert_eq!(got, sections());
    assert_eq!(saved(&loaded, &got), bytes);
    // `load` reads the same file and drops the sections.
    assert!(OnlineSemanticMap::load(bytes.as_slice()).unwrap() == map);
    // No sections: `save` and `save_with_sections(&[])` are the same bytes.
    let mut plain = Vec::new();
    map.save(&mut plain).unwrap();
    assert_eq!(plain, saved(&map, &[]));
    let (_, none) = OnlineSemanticMap::load_with_sections(plain.as_slice()).unwrap();
    assert!(none.is_empty());
    // Every byte of a section is covered by the checksum.
    let mut bad = bytes.clone();
    let i = bytes.len() - 4 - 1 - 16 - 8 - 100;
    bad[i] ^= 1;
    let err = OnlineSemanticMap::load(bad.as_slice()).unwrap_err();
    assert!(matches!(err, MapError::ChecksumMismatch { .. }), "{err}");
}

#[test]
fn sections_round_trip_through_files() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("room.map");
    let map = bounded_map();
    map.save_to_path_with_sections(&path, &sections()).unwrap();
    let (loaded, got) = OnlineSemanticMap::load_from_path_with_sections(&path).unwrap();
    assert!(loaded == map);
    assert_eq!(got, sections());
    assert!(OnlineSemanticMap::load_from_path(&path).unwrap() == map);
    // Nothing but the file is left in the folder.
    let names: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["room.map"]);
}

#[test]
fn duplicate_tags_are_refused_on_save_and_on_load() {
    let map = bounded_map();
    let twice = [
        MapSection::new(*b"TRACKER1", vec![1]),
        MapSection::new(*b"TRACKER1", vec![2]),
    ];
    let mut out = Vec::new();
    let err = map.save_with_sections(&mut out, &twice).unwrap_err();
    assert!(matches!(err, MapError::InvalidSections { .. }), "{err}");
    assert!(err.to_string().contains("TRACKER1"), "{err}");
    assert!(out.is_empty(), "nothing is written");
    // A file whose second tag is patched to the first's.
    let two = [
        MapSection::new(*b"TRACKER1", vec![1]),
        MapSection::new(*b"TRACKER2", vec![2]),
    ];
    let mut bytes = saved(&map, &two);
    let second_tag = bytes.len() - 4 - 1 - 8 - 8;
    assert_eq!(&bytes[second_tag..second_tag + 8], b"TRACKER2");
    bytes[second_tag + 7] = b'1';
    let err = corrupt(&resealed(bytes));
    assert!(err.contains("TRACKER1") && err.contains("twice"), "{err}");
    // Saving to a path refuses them too, and leaves no file.
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.map");
    let err = map.save_to_path_with_sections(&path, &twice).unwrap_err();
    assert!(err.to_string().contains("m.map"), "{err}");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
}

#[test]
fn section_counts_and_lengths_beyond_the_payload_are_refused_before_allocating() {
    let map = bounded_map();
    let bytes = saved(&map, &[MapSection::new(*b"TRACKER1", vec![9; 10])]);
    let n_sections = bytes.len() - 4 - 10 - 8 - 8 - 4;
    assert_eq!(bytes[n_sections..n_sections + 4], 1u32.to_le_bytes());
    let len_at = n_sections + 4 + 8;
    for (at, value, what) in [
        (n_sections, u64::from(u32::MAX), "section count"),
        (n_sections, 2, "section count"),
        (len_at, u64::MAX, "section length"),
        (len_at, 1 << 40, "section length"),
        (len_at, 11, "section length"),
    ] {
        let mut bad = bytes.clone();
        if what == "section count" {
            bad[at..at + 4].copy_from_slice(&(value as u32).to_le_bytes());
        } else {
            bad[at..at + 8].copy_from_slice(&value.to_le_bytes());
        }
        let err = corrupt(&resealed(bad));
        assert!(
            err.contains(what) && err.contains("does not fit"),
            "{value}: {err}"
        );
    }
    // A shorter length leaves bytes over.
    let mut bad = bytes.clone();
    bad[len_at..len_at + 8].copy_from_slice(&9u64.to_le_bytes());
    let err = corrupt(&resealed(bad));
    assert!(err.contains("1 bytes left after the last section"), "{err}");
}

/// Offsets from the end of a file without sections: the fields after the superpoints.
struct Tail {
    kind: usize,
    max: usize,
    latest_frame: usize,
    next_id: usize,
    last_id: usize,
    last_seen: usize,
}

fn tail(bytes: &[u8]) -> Tail {
    let n_sections = bytes.len() - 4 - 4;
    assert_eq!(bytes[n_sections..n_sections + 4], [0; 4]);
    let next_id = n_sections - 8;
    let latest_frame = next_id - 8;
    let max = latest_frame - 8;
    let kind = max - 1;
    Tail {
        kind,
        max,
        latest_frame,
        next_id,
        last_id: kind - 16,
        last_seen: kind - 8,
    }
}

fn patched(bytes: &[u8], at: usize, v: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + v.len()].copy_from_slice(v);
    resealed(b)
}

#[test]
fn the_version_2_fields_are_validated() {
    let map = bounded_map();
    let bytes = saved(&map, &[]);
    let t = tail(&bytes);
    let last = map.snapshot().last().unwrap();
    assert_eq!(bytes[t.kind], 1);
    assert_eq!(bytes[t.max..t.max + 8], 5u64.to_le_bytes());
    assert_eq!(
        bytes[t.latest_frame..t.latest_frame + 8],
        map.latest_frame().to_le_bytes()
    );
    assert_eq!(
        bytes[t.last_id..t.last_id + 8],
        (last.index as u64).to_le_bytes()
    );
    assert_eq!(
        bytes[t.last_seen..t.last_seen + 8],
        last.last_seen.to_le_bytes()
    );
    let cases: [(usize, Vec<u8>, &str); 8] = [
        (t.kind, vec![2], "capacity kind 2"),
        (t.kind, vec![0], "unbounded capacity with max_superpoints 5"),
        (
            t.max,
            0u64.to_le_bytes().to_vec(),
            "capacity.max_superpoints",
        ),
        (
            t.max,
            4u64.to_le_bytes().to_vec(),
            "5 superpoints in a map bounded to 4",
        ),
        (
            t.latest_frame,
            (last.last_seen - 1).to_le_bytes().to_vec(),
            "after latest_frame",
        ),
        (
            t.next_id,
            (last.index as u64).to_le_bytes().to_vec(),
            "not below next_id",
        ),
        (
            t.last_id,
            0u64.to_le_bytes().to_vec(),
            "ids not strictly increasing",
        ),
        (
            t.last_seen,
            u64::MAX.to_le_bytes().to_vec(),
            "after latest_frame",
        ),
    ];
    for (at, value, expected) in cases {
        let err = corrupt(&patched(&bytes, at, &value));
        assert!(err.contains(expected), "{expected}: {err}");
    }
    // The largest budget loads; a bounded map with fewer superpoints than its budget too.
    let big = (ardet_map::MAX_SUPERPOINTS as u64).to_le_bytes();
    let loaded = OnlineSemanticMap::load(patched(&bytes, t.max, &big).as_slice()).unwrap();
    assert_eq!(
        loaded.config().capacity,
        MapCapacity::Bounded {
            max_superpoints: ardet_map::MAX_SUPERPOINTS
        }
    );
}

#[test]
fn newer_versions_are_refused_naming_found_and_supported() {
    let bytes = saved(&bounded_map(), &sections());
    for version in [0, FORMAT_VERSION + 1, 7, u32::MAX] {
        let mut bad = bytes.clone();
        bad[8..12].copy_from_slice(&version.to_le_bytes());
        let err = OnlineSemanticMap::load(bad.as_slice()).unwrap_err();
        match &err {
            MapError::UnsupportedVersion {
                found,
                oldest,
                supported,
            } => {
                assert_eq!((*found, *oldest, *supported), (version, 1, FORMAT_VERSION));
            }
            other => panic!("{version}: {other}"),
        }
        let message = err.to_string();
        assert!(
            message.contains(&format!("version {version} "))
                && message.contains(&format!("version {OLDEST_FORMAT_VERSION} up to version 2")),
            "{message}"
        );
    }
}

#[test]
fn truncation_of_a_file_with_sections_is_an_error_at_every_offset() {
    let bytes = saved(&bounded_map(), &sections()[1..]);
    for cut in 0..bytes.len() {
        match OnlineSemanticMap::load_with_sections(&bytes[..cut]) {
            Err(MapError::NotAMapFile { .. }) if cut == 0 => {}
            Err(MapError::Truncated { found_bytes, .. }) => assert_eq!(found_bytes, cut as u64),
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
}

#[test]
fn section_debug_shows_the_tag_and_length_only() {
    let s = MapSection::new(*b"TRACK\0\x01\xff", vec![0; 1 << 20]);
    assert_eq!(
        format!("{s:?}"),
        r#"MapSection { tag: b"TRACK\x00\x01\xff", len: 1048576 }"#
    );
}
