//! # ardet-synth
//!
//! Deterministic synthetic AR sessions.
#![deny(missing_docs)]
