//! One module per subcommand.

pub mod ablation;
pub mod categories;
pub mod detect;
pub mod eval;
pub mod import;
pub mod replay;
pub mod study;
pub mod sweep;
pub mod synth;
