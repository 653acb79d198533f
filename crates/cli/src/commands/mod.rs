//! One module per subcommand.

pub mod ablation;
pub mod categories;
pub mod detect;
pub mod eval;
pub mod replay;
pub mod sweep;
pub mod synth;
