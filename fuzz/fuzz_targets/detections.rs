//! libFuzzer driver of `ardet_fuzz_targets::detections` (its documentation says what the bytes mean).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| ardet_fuzz_targets::detections(data));
