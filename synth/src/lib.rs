//! # ardet-synth
//!
//! Deterministic synthetic AR sessions.
#![deny(missing_docs)]

pub mod gt;

pub use gt::GtInstance;
