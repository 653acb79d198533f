//! # ardet-fuse
//!
//! final score (Eq. 10) and alternative fusers.
#![deny(missing_docs)]
