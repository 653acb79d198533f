//! The detector families and their registry, [`FAMILIES`].
//!
//! One file per family, each a type implementing [`DetectorFamily`]. Adding a family is a new
//! file here, its `mod` line and its entry in [`FAMILIES`] (see the crate docs).

use crate::error::{Error, Result};
use crate::family::{DetectorFamily, OutputLayout};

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

impl OutputLayout {
    /// Every registered family, in registry order.
    pub fn registered() -> impl Iterator<Item = OutputLayout> {
        FAMILIES.iter().map(|&f| OutputLayout::new(f))
    }
}

impl std::str::FromStr for OutputLayout {
    type Err = Error;

    /// Parses a registered family's name or alias (`ultralytics`, `yolov8`, `yolo11`, `yolox`,
    /// `tf-ssd`, `ssd`).
    fn from_str(s: &str) -> Result<Self> {
        OutputLayout::registered()
            .find(|l| l.name() == s || l.family().aliases().contains(&s))
            .ok_or_else(|| Error::InvalidConfig {
                field: "output layout".into(),
                reason: format!("unknown layout {s:?} (expected {})", expected_names()),
            })
    }
}

/// The canonical names of the registry, `a, b or c`.
fn expected_names() -> String {
    let names: Vec<&str> = FAMILIES.iter().map(|f| f.name()).collect();
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => (*last).to_owned(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}
