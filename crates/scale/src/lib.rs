//! # ardet-scale
//!
//! points-in-box distance, metric size (Eq. 1), scale database, filter (Eq. 2).
#![deny(missing_docs)]
