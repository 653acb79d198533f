//! # ardet-map
//!
//! the online semantic map (Alg. 1), spatial index, save/load.
#![deny(missing_docs)]
