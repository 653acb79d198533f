//! `ardet`: run, check and benchmark AR-aware object detection from the command line.

mod commands;

use clap::{Parser, Subcommand};

/// ardet makes any off-the-shelf 2D object detector better inside a mobile AR session.
///
/// An AR framework (ARCore, ARKit, any VIO) knows the camera pose, the gravity direction, the
/// intrinsics and a sparse cloud of metric 3D points. ardet uses them to (1) rotate each frame
/// upright before the detector sees it, (2) reject detections whose metric size is implausible
/// for their class, and (3) keep an online 3D semantic map whose multi-view evidence re-scores
/// every new detection (Li et al., ISMAR 2020).
///
/// Conventions: metres, seconds; degrees only in options named `_deg`; OpenCV camera frame
/// (x right, y down, z forward); COCO category ids and names.
#[derive(Debug, Parser)]
#[command(name = "ardet", version, about, long_about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the 80 COCO detection categories: contiguous index, official COCO id, name.
    ///
    /// Detectors that emit contiguous class indices 0..79 are mapped to COCO ids with this
    /// table; every option and file that takes a category accepts either the id or the name.
    Categories(commands::categories::Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Categories(args) => commands::categories::run(&args),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
