//! The library half of the `ardet` binary: one module per subcommand (argument parsing and
//! printing over the libraries; the experiment harness is `ardet-experiment`).
//!
//! The binary (`src/main.rs`) parses arguments and calls these; the fuzz targets
//! (`crates/fuzz-targets`) and tests reach the same code, the replay stream reader among it,
//! without running a process.

pub mod commands;
