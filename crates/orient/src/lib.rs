//! # ardet-orient
//!
//! gravity -> roll, virtual upright camera, fused rotate+resize warp, box mapping.
#![deny(missing_docs)]
