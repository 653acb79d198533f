//! One module per subcommand.

pub mod categories;
pub mod detect;
pub mod eval;
pub mod replay;
pub mod synth;
pub mod ablation;
pub mod sweep;
