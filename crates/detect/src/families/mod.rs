//! The detector families and their registry, [`FAMILIES`].
//!
//! One file per family, each a type implementing [`DetectorFamily`]. Adding a family is a new
//! file here, its `mod` line and its entry in [`FAMILIES`] (see the crate docs).

use crate::family::DetectorFamily;

pub(crate) mod tf_ssd;
pub(crate) mod ultralytics;
pub(crate) mod yolox;

/// Every registered detector family, in order. Automatic recognition
/// ([`crate::DecoderBinding::select`]) asks each in this order (a match by output names wins
/// over any match by shape, else the first shape match wins), `--layout` parsing
/// ([`crate::OutputLayout`]'s `FromStr`) looks names and aliases up here, and the error
/// messages list the names and the reasons in this order.
pub static FAMILIES: &[&dyn DetectorFamily] = &[
    &ultralytics::Ultralytics,
    &yolox::Yolox::DEFAULT,
    &tf_ssd::TfSsd,
];
