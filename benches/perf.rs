//! `ardet-perf`: the hot paths' workloads as one tool. `check` is the deterministic performance
//! check; `time` and `export` serve the side-by-side comparisons with peers
//! (`scripts/compare-opencv` times `ardet-perf time` against OpenCV on the inputs `export`
//! wrote).
//!
//! `check` counts the instructions each hot path executes per call under valgrind (`cachegrind --cache-sim=no`) and compares them with
//! the committed baseline `benches/instructions.json`; a count that grows by more than the
//! margin fails the check. Wall-clock figures stay with criterion (`cargo bench`): on shared
//! 2-core machines their ±30 % noise hides any regression, while an instruction count is the
//! same on every run of the same binary, whatever else the machine is doing.
//!
//! `bash scripts/perf-counts` builds this binary in release and runs `check`; after a change
//! that moves a count on purpose, `bash scripts/perf-counts --update` records the new baseline
//! (commit it with the change, the diff shows every count that moved).
//!
//! How a count is taken: the binary runs a workload's setup, one warm-up call (buffers reach
//! their size) and then `n` calls, for two values of `n`, each in its own valgrind process;
//! the difference of the two totals divided by the difference of the two `n` is the cost of
//! one call, with setup, warm-up, process start and exit cancelled out. rayon runs with one
//! thread (`RAYON_NUM_THREADS=1`) so that no idle worker's spinning is counted.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail, ensure};
use ardet_benches::workloads;
use ardet_core::{
    ArFrame, FrameOutput, Fuser, Gravity, ImageView, MapContext, ScaleAssessment, ScaleContext,
    ScaleFilter, UprightView,
};
use ardet_eval::{CocoInstances, evaluate, results_from_json_str, results_to_json_string};
use ardet_fuse::PaperFuser;
use ardet_orient::warp::WarpKernel;
use ardet_orient::{Layout, PixelRect, Warper};
use ardet_scale::PaperScaleFilter;
use clap::{Parser, Subcommand};
use serde::{Deserialize, Serialize};

/// ardet's hot paths: instruction counts under valgrind checked against a baseline, wall-clock
/// timings and the inputs of the comparisons with peers.
#[derive(Debug, Parser)]
#[command(name = "ardet-perf", version, about, long_about = None)]
#[command(after_help = "\
Examples:
  bash scripts/perf-counts              build in release, then `check` (what CI runs)
  bash scripts/perf-counts --update     record a new baseline after an intended change
  ardet-perf list                       the workloads and what each measures
  ardet-perf run warp_rgb8 10           one workload, 1 warm-up + 10 calls (under valgrind)
  ardet-perf time warp_rgb8 --calls 500 wall-clock per call (min and median), one thread
  ardet-perf export target/warp         the warp workloads' input, geometry and outputs")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// List the workloads.
    List,
    /// Run one workload: its setup, one warm-up call, then ITERATIONS calls (the process
    /// `check` counts under valgrind).
    Run {
        /// A name from `list`.
        workload: String,
        /// Calls after the warm-up.
        iterations: u64,
    },
    /// Time one workload: setup, one warm-up call, then CALLS calls, each timed; prints
    /// `{"workload", "calls", "min_us", "median_us"}` as JSON.
    Time {
        /// A name from `list`.
        workload: String,
        /// Timed calls.
        #[arg(long, default_value_t = 200)]
        calls: usize,
    },
    /// Write the warp workloads' input frame (`frame.rgb`, 640x480 RGB8), their geometry
    /// (`geometry.json`: `dst_from_src`, pixel centres at +0.5, and the normalisation) and
    /// ardet's outputs (`warp_rgb8.rgb`, `warp_nchw_f32.f32` little-endian) into DIR.
    Export {
        /// The folder (created; files in it are replaced).
        dir: PathBuf,
    },
    /// Print the x86 extensions ardet's run-time dispatch chooses from and the warp kernel it
    /// chose (run under valgrind by `check`: valgrind's CPU is what the counts are taken on).
    Features,
    /// Count every workload under valgrind and compare with the baseline.
    Check {
        /// The committed baseline.
        #[arg(long, default_value = "benches/instructions.json")]
        baseline: PathBuf,
        /// Write the counts as the new baseline instead of failing on a difference.
        #[arg(long)]
        update: bool,
        /// Allowed growth over the baseline, in percent (with --update: the margin recorded).
        #[arg(long)]
        margin: Option<f64>,
        /// Only these workloads (default: all).
        #[arg(long = "only", value_name = "WORKLOAD")]
        only: Vec<String>,
    },
}

/// One measured call, set up.
type Call = Box<dyn FnMut()>;

/// A workload: its name, what one call is, how many calls the count spans, its setup.
struct Workload {
    name: &'static str,
    what: &'static str,
    /// Calls between the two counted runs (more for cheap calls, so that the count per call
    /// is exact to well below the margin).
    calls: u64,
    setup: fn() -> Call,
    /// Counted once per warp kernel the CPU under valgrind has (`name[kernel]`, through
    /// `ARDET_WARP_KERNEL`), so that a regression in any kernel shows, not only in the one
    /// this host dispatches.
    per_kernel: bool,
}

const WORKLOADS: &[Workload] = &[
    Workload {
        name: "warp_rgb8",
        what: "fused warp, 640x480 RGB8 -> 300x300 RGB8 at 30 deg (crop, stretched)",
        calls: 4,
        setup: warp_rgb8,
        per_kernel: true,
    },
    Workload {
        name: "warp_nchw_f32",
        what: "fused warp, 640x480 RGB8 -> 300x300 NCHW f32 tensor, x/127.5 - 1, at 30 deg",
        calls: 4,
        setup: warp_nchw_f32,
        per_kernel: true,
    },
    Workload {
        name: "scale_filter",
        what: "PaperScaleFilter::assess, 10 boxes x 1,000 points",
        calls: 50,
        setup: scale_filter,
        per_kernel: false,
    },
    Workload {
        name: "map_frame",
        what: "OnlineSemanticMap::observe_frame, 10 detections, 2,000 superpoints",
        calls: 50,
        setup: map_frame,
        per_kernel: false,
    },
    Workload {
        name: "fuse",
        what: "PaperFuser (Eq. 9) over 10 detections",
        calls: 1000,
        setup: fuse,
        per_kernel: false,
    },
    Workload {
        name: "pipeline_frame",
        what: "paper pipeline without the DNN: one 30 deg frame (warp, scale, map, fuse)",
        calls: 4,
        setup: pipeline_frame,
        per_kernel: false,
    },
    Workload {
        name: "coco_eval_500",
        what: "COCO bbox evaluation of a 500-image set, JSON parsing included",
        calls: 2,
        setup: coco_eval,
        per_kernel: false,
    },
];

fn warp_rgb8() -> Call {
    use workloads::orient::{H, OUT, W, crop_stretch, frame_pixels};
    let pixels = frame_pixels();
    let a = crop_stretch(30.0);
    let mut warper = Warper::new();
    let mut rgb = vec![0u8; (3 * OUT * OUT) as usize];
    Box::new(move || {
        let image = ImageView::rgb8(&pixels, W, H).expect("valid image");
        warper
            .warp_into_rgb8(&image, black_box(&a), OUT, OUT, [0; 3], &mut rgb)
            .expect("warp");
        black_box(&rgb);
    })
}

fn warp_nchw_f32() -> Call {
    use workloads::orient::{H, OUT, W, crop_stretch, frame_pixels, ssd_spec};
    let pixels = frame_pixels();
    let a = crop_stretch(30.0);
    let spec = ssd_spec(Layout::Nchw);
    let mut warper = Warper::new();
    let mut tensor = vec![0f32; (3 * OUT * OUT) as usize];
    Box::new(move || {
        let image = ImageView::rgb8(&pixels, W, H).expect("valid image");
        let full = PixelRect::full(OUT, OUT);
        warper
            .warp_into_tensor(&image, black_box(&a), full, &spec, &mut tensor)
            .expect("warp");
        black_box(&tensor);
    })
}

fn scale_filter() -> Call {
    use workloads::scale::{frame, intrinsics, pose};
    let (world, dets) = frame(1000);
    let mut filter = PaperScaleFilter::default();
    let mut out: Vec<ScaleAssessment> = Vec::with_capacity(dets.len());
    Box::new(move || {
        let frame = ArFrame::new(intrinsics(), pose(), Gravity::arcore_world()).with_points(&world);
        let upright = UprightView::identity(&frame);
        out.clear();
        filter
            .assess(
                &ScaleContext::new(&frame, &upright),
                black_box(&dets),
                &mut out,
            )
            .expect("shipped DB covers all labels");
        black_box(&out);
    })
}

fn map_frame() -> Call {
    use workloads::map::{frame_camera, paper_frames};
    let (mut map, frames) = paper_frames(128);
    let mut p_map = Vec::with_capacity(10);
    let mut k = 0;
    Box::new(move || {
        let frame = &frames[k % frames.len()];
        k += 1;
        p_map.clear();
        map.observe_frame(
            &MapContext::new(0, frame_camera(frame)),
            black_box(frame),
            &mut p_map,
        )
        .expect("valid frame");
        black_box(&p_map);
    })
}

fn fuse() -> Call {
    let (dets, factors) = workloads::scale::fuse_inputs();
    Box::new(move || {
        let p: f64 = dets
            .iter()
            .zip(&factors)
            .map(|(d, f)| PaperFuser.fuse(black_box(d), black_box(f)))
            .sum();
        black_box(p);
    })
}

fn pipeline_frame() -> Call {
    let inputs = workloads::pipeline::inputs();
    let mut output = FrameOutput::default();
    let mut pipeline = inputs.warm_pipeline(&mut output);
    Box::new(move || {
        pipeline
            .run_into(black_box(&inputs.frame()), &mut output)
            .expect("pipeline runs");
        black_box(&output);
    })
}

fn coco_eval() -> Call {
    let (gt, dets) = workloads::eval::synthetic_set(500);
    let gt_json = gt.to_json_string();
    let dt_json = results_to_json_string(&dets);
    Box::new(move || {
        let gt = CocoInstances::from_json_str("gt", black_box(&gt_json)).expect("valid gt");
        let dt = results_from_json_str("dt", black_box(&dt_json)).expect("valid dt");
        let stats = evaluate(&gt, &dt).expect("valid set").summary();
        black_box(stats);
    })
}

/// `ardet-perf export DIR`: what `warp_rgb8` and `warp_nchw_f32` read, and what they write.
fn export(dir: &Path) -> Result<()> {
    use workloads::orient::{H, OUT, W, crop_stretch, frame_pixels, ssd_spec};
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let pixels = frame_pixels();
    let image = ImageView::rgb8(&pixels, W, H).expect("valid image");
    let a = crop_stretch(30.0);
    let spec = ssd_spec(Layout::Nchw);
    let mut warper = Warper::new();
    let mut rgb = vec![0u8; (3 * OUT * OUT) as usize];
    warper.warp_into_rgb8(&image, &a, OUT, OUT, [0; 3], &mut rgb)?;
    let mut tensor = vec![0f32; (3 * OUT * OUT) as usize];
    warper.warp_into_tensor(&image, &a, PixelRect::full(OUT, OUT), &spec, &mut tensor)?;
    let m = a.matrix();
    let geometry = serde_json::json!({
        "width": W,
        "height": H,
        "out": OUT,
        "dst_from_src": [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]]],
        "pixel_centres": 0.5,
        "pad": [0, 0, 0],
        "normalise": {"scale": spec.scale, "mean": spec.mean, "std": spec.std},
    });
    let floats: Vec<u8> = tensor.iter().flat_map(|v| v.to_le_bytes()).collect();
    for (name, bytes) in [
        ("frame.rgb", pixels.as_slice()),
        ("warp_rgb8.rgb", rgb.as_slice()),
        ("warp_nchw_f32.f32", floats.as_slice()),
        ("geometry.json", geometry.to_string().as_bytes()),
    ] {
        write_atomically(&dir.join(name), bytes)?;
    }
    println!(
        "wrote frame.rgb, geometry.json, warp_rgb8.rgb, warp_nchw_f32.f32 to {}",
        dir.display()
    );
    Ok(())
}

/// The baseline file.
#[derive(Debug, Serialize, Deserialize)]
struct Baseline {
    /// What the counts depend on besides the code: a count is compared only with one taken
    /// under the same compiler, valgrind and dispatched instruction sets.
    rustc: String,
    valgrind: String,
    /// The x86 extensions ardet's run-time dispatch found under valgrind (valgrind emulates
    /// up to AVX2: AVX-512 kernels are never counted), and `warp=` the warp kernel chosen.
    cpu_features: Vec<String>,
    /// Allowed growth in percent.
    margin_percent: f64,
    workloads: Vec<Count>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Count {
    name: String,
    what: String,
    instructions_per_call: u64,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Cmd::List => {
            for w in WORKLOADS {
                println!("{:<16} {}", w.name, w.what);
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Time { workload, calls } => {
            ensure!(calls > 0, "--calls must be at least 1");
            let w = find(&workload)?;
            let mut call = (w.setup)();
            call();
            let mut us: Vec<f64> = (0..calls)
                .map(|_| {
                    let t = std::time::Instant::now();
                    call();
                    t.elapsed().as_secs_f64() * 1e6
                })
                .collect();
            us.sort_by(f64::total_cmp);
            let json = serde_json::json!({
                "workload": w.name,
                "calls": calls,
                "min_us": us[0],
                "median_us": us[calls / 2],
            });
            println!("{json}");
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Export { dir } => {
            export(&dir)?;
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Features => {
            let kernel = WarpKernel::active().name();
            println!("{} warp={kernel}", cpu_features().join(" "));
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Run {
            workload,
            iterations,
        } => {
            let w = find(&workload)?;
            let mut call = (w.setup)();
            call();
            for _ in 0..iterations {
                call();
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Check {
            baseline,
            update,
            margin,
            only,
        } => check(&baseline, update, margin, &only),
    }
}

/// The x86 extensions the kernels dispatch on, as detected here.
fn cpu_features() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        let mut found = vec!["sse2"];
        if std::arch::is_x86_feature_detected!("ssse3") {
            found.push("ssse3");
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            found.push("avx2");
        }
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
        {
            found.push("avx512bw");
        }
        found
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        vec![std::env::consts::ARCH]
    }
}

fn find(name: &str) -> Result<&'static Workload> {
    WORKLOADS.iter().find(|w| w.name == name).with_context(|| {
        let names: Vec<_> = WORKLOADS.iter().map(|w| w.name).collect();
        format!(
            "no workload {name:?}; the workloads are {}",
            names.join(", ")
        )
    })
}

const DEFAULT_MARGIN_PERCENT: f64 = 1.0;

fn check(path: &Path, update: bool, margin: Option<f64>, only: &[String]) -> Result<ExitCode> {
    ensure!(
        !cfg!(debug_assertions),
        "this is a debug build, whose counts say nothing about the release code: build with \
         --release (bash scripts/perf-counts does)"
    );
    if let Some(m) = margin {
        ensure!(
            m.is_finite() && m >= 0.0,
            "--margin must be a percentage ≥ 0, got {m}"
        );
    }
    let selected: Vec<&Workload> = if only.is_empty() {
        WORKLOADS.iter().collect()
    } else {
        only.iter().map(|n| find(n)).collect::<Result<_>>()?
    };
    let old = if path.exists() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let b: Baseline = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a baseline file", path.display()))?;
        Some(b)
    } else if update {
        None
    } else {
        bail!(
            "{}: no such baseline; record one with `bash scripts/perf-counts --update`",
            path.display()
        );
    };
    let exe = std::env::current_exe().context("locating this binary")?;
    let env = Environment::probe(&exe)?;
    if let (Some(b), false) = (&old, update) {
        env.comparable_with(b, path)?;
    }

    let kernels: Vec<&str> = WarpKernel::ALL
        .into_iter()
        .filter(|k| env.has_kernel(*k))
        .map(WarpKernel::name)
        .collect();
    let mut counts = Vec::new();
    for w in &selected {
        let variants: Vec<(String, Option<&str>)> = if w.per_kernel {
            kernels
                .iter()
                .map(|k| (format!("{}[{k}]", w.name), Some(*k)))
                .collect()
        } else {
            vec![(w.name.to_string(), None)]
        };
        for (name, kernel) in variants {
            eprintln!("counting {name} ({} calls, twice under valgrind)…", w.calls);
            let low = instructions(&exe, w.name, kernel, 1)?;
            let high = instructions(&exe, w.name, kernel, 1 + w.calls)?;
            ensure!(
                high > low,
                "{name}: {high} instructions for {} calls but {low} for 1: the count is not \
                 repeatable",
                1 + w.calls,
            );
            counts.push(Count {
                name,
                what: w.what.into(),
                instructions_per_call: (high - low + w.calls / 2) / w.calls,
            });
        }
    }

    let margin = margin
        .or(old.as_ref().map(|b| b.margin_percent))
        .unwrap_or(DEFAULT_MARGIN_PERCENT);
    println!("{:<26} {:<13} {:<13} change", "workload", "baseline", "now");
    let mut failed = Vec::new();
    for v in compare(old.as_ref(), &counts) {
        let (base, change) = match (v.baseline, v.change_percent) {
            (Some(b), Some(pct)) => (b.to_string(), format!("{pct:+.2} %")),
            _ => ("-".into(), "new".into()),
        };
        println!("{:<26} {:<13} {:<13} {}", v.name, base, v.now, change);
        match (v.change_percent, update) {
            (Some(pct), _) if pct > margin => failed.push(format!("{} {pct:+.2} %", v.name)),
            (None, false) => failed.push(format!("{} (not in the baseline)", v.name)),
            _ => {}
        }
    }
    println!(
        "instructions per call; margin {margin} %; {}, {}, dispatch under valgrind: {}",
        env.rustc,
        env.valgrind,
        env.cpu_features.join(" ")
    );

    if update {
        let mut workloads = old.map(|b| b.workloads).unwrap_or_default();
        for c in counts {
            match workloads.iter_mut().find(|o| o.name == c.name) {
                Some(o) => *o = c,
                None => workloads.push(c),
            }
        }
        workloads.retain(|o| {
            let base = o.name.split('[').next().unwrap_or_default();
            WORKLOADS.iter().any(|w| w.name == base)
        });
        let baseline = Baseline {
            rustc: env.rustc,
            valgrind: env.valgrind,
            cpu_features: env.cpu_features,
            margin_percent: margin,
            workloads,
        };
        write_atomically(
            path,
            (serde_json::to_string_pretty(&baseline)? + "\n").as_bytes(),
        )?;
        println!("wrote {}", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    if failed.is_empty() {
        println!("ok: no count grew by more than {margin} %");
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "FAILED: {} (if intended, record them: bash scripts/perf-counts --update)",
            failed.join(", ")
        );
        Ok(ExitCode::FAILURE)
    }
}

/// One workload's count against the baseline's.
#[derive(Debug, PartialEq)]
struct Verdict {
    name: String,
    baseline: Option<u64>,
    now: u64,
    /// `100 · (now − baseline) / baseline`; `None` for a workload the baseline lacks.
    change_percent: Option<f64>,
}

/// The change of each count from the baseline's (a check fails where it exceeds the margin).
fn compare(old: Option<&Baseline>, counts: &[Count]) -> Vec<Verdict> {
    counts
        .iter()
        .map(|c| {
            let baseline = old.and_then(|b| {
                b.workloads
                    .iter()
                    .find(|o| o.name == c.name)
                    .map(|o| o.instructions_per_call)
            });
            let now = c.instructions_per_call;
            Verdict {
                name: c.name.clone(),
                baseline,
                now,
                change_percent: baseline
                    .map(|b| 100.0 * (now as f64 - b as f64) / (b.max(1)) as f64),
            }
        })
        .collect()
}

/// What a count depends on besides the code.
struct Environment {
    rustc: String,
    valgrind: String,
    cpu_features: Vec<String>,
}

impl Environment {
    fn probe(exe: &Path) -> Result<Self> {
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let rustc = first_line(Command::new(&rustc).arg("-V"), "rustc -V")?;
        let valgrind = first_line(Command::new("valgrind").arg("--version"), "valgrind")?;
        // The extensions the dispatch sees inside valgrind, not on the host.
        let features = first_line(
            valgrind_command(exe).arg("features"),
            "the feature probe under valgrind",
        )?;
        Ok(Environment {
            rustc,
            valgrind,
            cpu_features: features.split_whitespace().map(String::from).collect(),
        })
    }

    /// Whether the CPU under valgrind runs `kernel` (from the feature probe).
    fn has_kernel(&self, kernel: WarpKernel) -> bool {
        match kernel {
            WarpKernel::Portable | WarpKernel::Simd | WarpKernel::Sse2 => true,
            k => self.cpu_features.iter().any(|f| f == k.name()),
        }
    }

    fn comparable_with(&self, b: &Baseline, path: &Path) -> Result<()> {
        let differs = |what: &str, then: &str, now: &str| {
            anyhow::anyhow!(
                "{}: the baseline was counted with {what} {then:?}, this run has {now:?}; \
                 counts are comparable only under the same one: record a new baseline with \
                 `bash scripts/perf-counts --update`",
                path.display()
            )
        };
        if b.rustc != self.rustc {
            return Err(differs("rustc", &b.rustc, &self.rustc));
        }
        if b.valgrind != self.valgrind {
            return Err(differs("valgrind", &b.valgrind, &self.valgrind));
        }
        let (then, now) = (b.cpu_features.join(" "), self.cpu_features.join(" "));
        if then != now {
            return Err(differs("the CPU extensions", &then, &now));
        }
        Ok(())
    }
}

fn valgrind_command(exe: &Path) -> Command {
    let mut c = Command::new("valgrind");
    c.args([
        "--tool=cachegrind",
        "--cache-sim=no",
        "--cachegrind-out-file=/dev/null",
    ])
    .arg(exe)
    .env("RAYON_NUM_THREADS", "1");
    c
}

fn first_line(cmd: &mut Command, what: &str) -> Result<String> {
    let out = cmd.output().with_context(|| format!("running {what}"))?;
    ensure!(
        out.status.success(),
        "{what} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or_default()
        .trim()
        .to_string())
}

/// Total instructions of `exe run workload iterations` under cachegrind (its `I refs` line),
/// with `ARDET_WARP_KERNEL=kernel` where given.
fn instructions(exe: &Path, workload: &str, kernel: Option<&str>, iterations: u64) -> Result<u64> {
    let mut command = valgrind_command(exe);
    if let Some(k) = kernel {
        command.env("ARDET_WARP_KERNEL", k);
    }
    let out = command
        .args(["run", workload, &iterations.to_string()])
        .output()
        .context("running valgrind (is it installed?)")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    ensure!(
        out.status.success(),
        "{workload} under valgrind failed ({}): {}",
        out.status,
        stderr.trim()
    );
    let line = stderr
        .lines()
        .find(|l| l.contains("I") && l.contains("refs:"))
        .with_context(|| format!("{workload}: no `I refs` line in valgrind's output: {stderr}"))?;
    let digits: String = line
        .split("refs:")
        .nth(1)
        .unwrap_or_default()
        .chars()
        .filter(char::is_ascii_digit)
        .collect();
    digits
        .parse()
        .with_context(|| format!("{workload}: cannot read the count in {line:?}"))
}

/// Writes `bytes` to `path` through a temporary file in the same folder (fsync, rename), so
/// that a failed write leaves the old file.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("creating a temporary file in {}", dir.display()))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("writing {}", tmp.path().display()))?;
    tmp.persist(path)
        .with_context(|| format!("renaming into {}", path.display()))?;
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(|| format!("syncing {}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(name: &str, n: u64) -> Count {
        Count {
            name: name.into(),
            what: String::new(),
            instructions_per_call: n,
        }
    }

    fn baseline(counts: Vec<Count>) -> Baseline {
        Baseline {
            rustc: "rustc 1.95.0".into(),
            valgrind: "valgrind-3.19.0".into(),
            cpu_features: vec!["sse2".into()],
            margin_percent: 1.0,
            workloads: counts,
        }
    }

    #[test]
    fn changes_are_relative_to_the_baseline() {
        let b = baseline(vec![count("warp", 1000), count("map", 200)]);
        let v = compare(
            Some(&b),
            &[count("warp", 1011), count("map", 190), count("new", 5)],
        );
        assert_eq!(v[0].baseline, Some(1000));
        assert!((v[0].change_percent.expect("in the baseline") - 1.1).abs() < 1e-12);
        assert!((v[1].change_percent.expect("in the baseline") + 5.0).abs() < 1e-12);
        assert_eq!((v[2].baseline, v[2].change_percent), (None, None));
    }

    #[test]
    fn a_baseline_of_another_compiler_is_refused() {
        let b = baseline(vec![]);
        let env = Environment {
            rustc: "rustc 1.96.0".into(),
            valgrind: b.valgrind.clone(),
            cpu_features: b.cpu_features.clone(),
        };
        let err = env
            .comparable_with(&b, Path::new("benches/instructions.json"))
            .expect_err("another rustc");
        assert!(err.to_string().contains("rustc"), "{err}");
        let same = Environment {
            rustc: b.rustc.clone(),
            ..env
        };
        same.comparable_with(&b, Path::new("x"))
            .expect("the same environment");
    }

    #[test]
    fn every_workload_sets_up_and_runs() {
        for w in WORKLOADS {
            let mut call = (w.setup)();
            call();
            call();
        }
        assert!(find("nope").is_err());
    }
}
