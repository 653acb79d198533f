//! The library half of the `ardet` binary: one module per subcommand and the ablation harness.
//!
//! The binary (`src/main.rs`) parses arguments and calls these; the fuzz targets
//! (`crates/fuzz-targets`) and tests reach the same code, the replay stream reader among it,
//! without running a process.

pub mod ablation;
pub mod commands;
pub mod output;
