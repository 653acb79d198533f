//! `ardet`: run, check and benchmark AR-aware object detection from the command line.

use ardet_cli::commands;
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
const EXAMPLES: &str = "\
Examples:
  ardet ablation                                 the paper's Tables 1 and 2 on 12 synthetic rooms
  ardet ablation --detector onnx:yolox_nano_416.onnx --sessions 2
                                                 the same with a real detector on the renders
  ardet ablation --seeds 5                       every row's mean AP and 95 % interval over 5 seeds
  ardet ablation --shard 2/4 --out s2            one of 4 independent jobs; then
  ardet merge s1 s2 s3 s4 --out out/ablation     the same bytes as the unsharded run
  ardet sweep --param depth-noise --values 0,0.01,0.02,0.05
                                                 AP per configuration as the VIO gets noisier
  ardet synth --rooms 2 --images --out data      write sessions (session.json, frames.jsonl, PNGs, COCO GT)
  ardet synth overlay --session data/room_00 --view upright --out overlays
  ardet detect --model yolox_nano_416.onnx photo.jpg --gravity 1,0,0 --out overlays
                                                 a photo taken in landscape, corrected upright first
  ardet eval --gt gt.json --dt detections.json --json
  ardet replay stream.jsonl                      every factor of the scale test and the semantic map
  ardet import realdata ../shared/realdata --out real --points 300
                                                 real SUN RGB-D / ScanNet frames as sessions (depth, COCO GT)
  ardet study sizes --from real                  metric size from those frames' boxes vs the truth
  ardet objects --session data/room_00 --out objs   persistent 3D objects, overlay and top-down plot
  ardet soak --minutes 60 --budget 4096          one hour at 30 fps: memory and cost stay flat

Run `ardet <command> --help` for each command's options.";

#[derive(Debug, Parser)]
#[command(
    name = "ardet",
    version,
    about,
    long_about,
    propagate_version = true,
    after_long_help = EXAMPLES
)]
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
    /// COCO bbox evaluation, number for number as pycocotools' COCOeval.
    ///
    /// Prints the 12 lines of `COCOeval.summarize()`, or with `--json` the 12 numbers
    /// `{"AP":…,"AP50":…,…,"ARl":…}` at full precision.
    Eval(commands::eval::Args),
    /// Replay a JSON-lines stream of detections through the scale test and the semantic map.
    ///
    /// Input: one frame per line, `{"camera_center":[x,y,z], "detections":[{"label":"chair"
    /// or 62, "p":0.8, "loc":[x,y,z] or null, "size":[D_w,D_h] or null}]}`. Output: one line
    /// per detection, `{"frame":i,"det":j,"label":…,"p_l":…,"p_scale":…,"p_map":…,"p":…}`,
    /// numbers at full precision, so the map can be checked against a reference.
    Replay(commands::replay::Args),
    /// Synthetic AR sessions: rooms of OBJ furniture settled by physics, handheld trajectories,
    /// VIO poses and points, renders and COCO ground truth (original and upright views).
    ///
    /// `ardet synth --rooms N --seed S --out DIR [--images]` writes DIR/room_NN session
    /// folders; `ardet synth overlay` draws their GT boxes; `ardet synth furniture` writes the
    /// shipped furniture meshes.
    Synth(commands::synth::Args),
    /// Run an ONNX detector (YOLOv8/YOLO11, YOLOX, TF-OD-API SSD; COCO-80) on photos.
    ///
    /// `ardet detect --model M.onnx IMAGE... [--gravity gx,gy,gz] [--out DIR] [--threads N]`
    /// prints each photo's detections (boxes in the photo's pixels) and with `--out` writes
    /// `<stem>_detections.png` overlays. With `--gravity` (camera frame) the orientation
    /// stage rotates the photo upright first and the boxes are mapped back into the original.
    /// Needs the ONNX Runtime 1.31 library: `pip install onnxruntime==1.31.1`, found through
    /// ORT_DYLIB_PATH or where pip installs it.
    Detect(commands::detect::Args),
    /// The paper's ablation: Tables 1 and 2 for SSD, OC+SSD, SF+OC+SSD, OSM+OC+SSD, ALL (and
    /// SF+SSD, OSM+SSD), with the paper's published rows beside ours.
    ///
    /// Default: 12 synthetic rooms generated in memory from a fixed seed, the simulated SSD.
    /// Each row is scored in its own frame (upright ground truth for rows with OC, original
    /// otherwise), as the paper does. Writes results.json, the plots (AP per configuration,
    /// precision-recall at IoU .5, p_scale/p_map histograms for true vs false positives) and
    /// each row's COCO results under --out.
    Ablation(commands::ablation::Args),
    /// Rerun the ablation while one sensor parameter varies, and plot AP against it.
    ///
    /// `ardet sweep --param depth-noise --values 0,0.01,0.02,0.05` regenerates the synthetic
    /// sessions for each value (depth noise, points per frame, pose drift, gravity noise) or
    /// changes the simulated detector (roll sensitivity), then prints AP per configuration and
    /// writes sweep.json and sweep_<param>.png: how the quality of the VIO output affects the
    /// method, the paper's open question.
    Sweep(commands::sweep::Args),
    /// Merge the shards of a sharded `ablation` or `sweep` into the unsharded output.
    ///
    /// `ardet ablation --shard K/N --out shard_K` runs the sessions `i` with
    /// `floor(i·N/T) = K−1` and writes shard_K/partial.json; `ardet merge shard_1 … shard_N
    /// --out OUT` writes results.json, the tables, the plots and every row's COCO results
    /// byte for byte as the unsharded run would. Shards are independent jobs (a CI matrix, a
    /// Slurm array, `xargs -P`); every shard of one run is needed, each once.
    Merge(commands::merge::Args),
    /// Import real RGB-D frames with metric ground truth as session folders.
    ///
    /// `ardet import realdata|sunrgbd|scannet PATH --out DIR [--points N|all] [--seed S]`
    /// reads the realdata folder PATH (e.g. ../shared/realdata: 5 SUN RGB-D frames, 3 posed
    /// ScanNet frames; research-only data, keep it out of repositories) and writes one
    /// session per scene: DIR/sunrgbd_000001 … (each SUN RGB-D frame is its own world, so its
    /// own one-frame session) and DIR/scannet_scene0000_00 (3 frames of one scan). Each holds
    /// the JPEGs, the points in a +y-up world, quarter-resolution depth maps (depth/*.png,
    /// 16-bit millimetres), COCO ground truth for the original and the upright view, and
    /// annotations.json with every object's metric size for size studies. `--points 300`
    /// keeps 300 random points per frame, like a sparse VIO cloud. Every input is checked
    /// first; a bad file is reported by name and field and nothing is written.
    Import(commands::import::Args),
    /// Measurements on real captured data.
    ///
    /// `ardet study sizes --from DIR | --realdata ../shared/realdata [--points 100,300,1000]
    /// [--trials K] [--json]`: the
    /// metric size the scale filter computes from each ground-truth box (paper / depth /
    /// gravity estimator; all points, sampled points, depth map) against the objects' true
    /// size, per data set, with a log-log scatter plot. DIR comes from `ardet import`.
    Study(commands::study::Args),
    /// Persistent 3D objects of one session: ids, states, gravity-aligned boxes.
    ///
    /// `ardet objects --session S [--detector sim|onnx:M|recorded] [--json] [--out D]` runs
    /// the paper's pipeline and the object stage over S and lists every object (id, label,
    /// state, box centre/size/yaw in the world, views) beside the true 3D box it matches;
    /// --out adds objects.json, an overlay of the projected boxes and a top-down plot.
    Objects(commands::objects::Args),
    /// An hour of generated detections through the map and the object stage.
    ///
    /// `ardet soak --minutes 60 [--budget N] [--json]`: 30 fps, 10 detections a frame, a
    /// corridor of new furniture; prints per minute the superpoints, objects, resident
    /// memory and per-frame cost, to show they stay flat once the budget is reached.
    Soak(commands::soak::Args),
}

/// Prints an error as its chain of causes, without a backtrace, and exits 1.
fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", ardet_experiment::error_text::error_chain(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Categories(args) => commands::categories::run(&args),
        Command::Eval(args) => commands::eval::run(&args),
        Command::Synth(args) => commands::synth::run(&args),
        Command::Replay(args) => commands::replay::run(&args),
        Command::Detect(args) => commands::detect::run(&args),
        Command::Ablation(args) => commands::ablation::run(&args),
        Command::Sweep(args) => commands::sweep::run(&args),
        Command::Merge(args) => commands::merge::run(&args),
        Command::Import(args) => commands::import::run(&args),
        Command::Study(args) => commands::study::run(&args),
        Command::Objects(args) => commands::objects::run(&args),
        Command::Soak(args) => commands::soak::run(&args),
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
