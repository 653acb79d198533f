//! Map files of format version 1 still load: `tests/data/map_v1.bin` is a version-1 file, and
//! it loads as the map it was saved from, unbounded, every `last_seen` 0, no sections.
//!
//! Provenance: written by `OnlineSemanticMap::save` at commit 54fd03e, the last commit whose
//! writer wrote version 1, from [`fixture_map`] (7,917 bytes). It cannot be regenerated — this
//! build writes version 2 — which is the point: it pins the version-1 reader against bytes the
//! version-1 writer really produced. `fixture_map` must therefore keep building the same map
//! (it only uses `common::long_stream`, `new_map` and `run`).

mod common;

use ardet_map::persist::FORMAT_VERSION;
use ardet_map::{MapCapacity, OnlineSemanticMap};
use common::*;

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/map_v1.bin");

/// The map the fixture was saved from.
fn fixture_map() -> OnlineSemanticMap {
    let mut map = new_map(0.7);
    run(&mut map, &long_stream(5, 60));
    map
}

fn fixture() -> Vec<u8> {
    std::fs::read(FIXTURE).unwrap_or_else(|e| panic!("{FIXTURE}: {e}"))
}

#[test]
fn the_fixture_is_a_version_1_file() {
    let bytes = fixture();
    assert_eq!(&bytes[..8], b"ARDETMAP");
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 1);
    assert_eq!(bytes.len(), 7917);
}

#[test]
fn a_version_1_file_loads_as_the_map_it_was_saved_from() {
    let expected = fixture_map();
    let (loaded, sections) = OnlineSemanticMap::load_with_sections(fixture().as_slice()).unwrap();
    assert!(sections.is_empty());
    assert_eq!(loaded.len(), 76);
    assert_eq!(bits(&loaded), bits(&expected));
    assert_eq!(loaded.config(), expected.config());
    assert_eq!(loaded.config().capacity, MapCapacity::Unbounded);
    // Version 1 has no clock: ids are positions, every last_seen is 0.
    assert_eq!(loaded.latest_frame(), 0);
    let ids: Vec<_> = ids(&loaded);
    assert_eq!(ids, (0..76).map(|i| (i, 0)).collect::<Vec<_>>());
    // The path reader agrees.
    let from_path = OnlineSemanticMap::load_from_path(FIXTURE).unwrap();
    assert!(from_path == loaded);
}

#[test]
fn a_version_1_map_continues_exactly_as_the_original_and_saves_as_version_2() {
    let mut original = fixture_map();
    let mut loaded = OnlineSemanticMap::load(fixture().as_slice()).unwrap();
    let more = long_stream(6, 40);
    // last_seen differs (0 after loading version 1), which an unbounded map never reads.
    assert_eq!(run(&mut loaded, &more), run(&mut original, &more));
    assert_eq!(bits(&loaded), bits(&original));

    let mut bytes = Vec::new();
    loaded.save(&mut bytes).unwrap();
    assert_eq!(bytes[8..12], FORMAT_VERSION.to_le_bytes());
    assert_eq!(FORMAT_VERSION, 2);
    let again = OnlineSemanticMap::load(bytes.as_slice()).unwrap();
    assert!(again == loaded);
}
