//! Calibrates the simulated detector against the paper's SSD row (issue 4 item 7): AP ≈ 8.0,
//! AR10 ≈ 24.0 (COCO, %) for the raw configuration — the original views, no stage.
//!
//! ```text
//! cargo run --release -p ardet-synth --example calibrate_sim_detector -- \
//!     [--seeds 1,2] [--rooms 12] [--params FILE] [--set KEY=VALUE]... [--grid KEY=V1,V2,...]... [--per-category]
//! ```
//!
//! It generates `--rooms` rooms (default 12, the default data set's size) for each calibration
//! data-set seed (default 1 and 2; never 0, the reporting seed that `ardet synth` and the
//! ablation use by default), runs the simulated detector on every original view with the
//! parameters of `--params` (default: the shipped ones) changed by every `--set` (a dotted
//! parameter name, e.g. `recall.base=0.9`), and at each point of the Cartesian product of the
//! `--grid` lists; evaluates with `ardet-eval`'s pycocotools-identical COCO evaluator; and prints
//! AP and AR10 (plus the other summary numbers) per point, and the point nearest the target
//! among those where true positives score higher than false positives on average. Each
//! point is also run on the upright views with the residual roll of the noisy gravity, the
//! paper's OC+SSD row (AP 10.7, AR10 30.0), as a check of the roll parameters;
//! `--per-category` adds each category's GT count and AP (original views). Write the chosen
//! values into `synth/data/sim_detector.toml` and `SimDetectorParams::default()`.

use std::error::Error;
use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::time::Instant;

use ardet_core::{Category, Gravity};
use ardet_eval::{CocoAnnotation, CocoCategory, CocoDetection, CocoEval, CocoImage, CocoInstances};
use ardet_session::GtInstance;
use ardet_synth::generate::{SynthConfig, generate_dataset};
use ardet_synth::sim_detector::{SimDetector, SimDetectorParams, SimFrameInput};

/// The data-set seed the reported figures use (`ardet synth` / `ardet ablation` default).
const REPORTING_SEED: u64 = 0;

/// The paper's SSD row (Tables 2 and 3): AP and AR10, %.
const TARGET_AP: f64 = 8.0;
const TARGET_AR10: f64 = 24.0;

/// One view of one frame, as the detector and the evaluator see it.
struct View {
    image_id: i64,
    session_seed: u64,
    frame_index: u64,
    roll_rad: f64,
    width: u32,
    height: u32,
    instances: Vec<GtInstance>,
}

struct Args {
    seeds: Vec<u64>,
    rooms: usize,
    params: Option<PathBuf>,
    set: Vec<(String, String)>,
    grid: Vec<(String, Vec<String>)>,
    per_category: bool,
}

fn key_value(text: &str, flag: &str) -> Result<(String, String), Box<dyn Error>> {
    let (k, v) = text
        .split_once('=')
        .ok_or_else(|| format!("{flag} {text:?}: expected KEY=VALUE"))?;
    Ok((k.trim().to_owned(), v.trim().to_owned()))
}

fn parse_args() -> Result<Args, Box<dyn Error>> {
    let mut args = Args {
        seeds: vec![1, 2],
        rooms: 12,
        params: None,
        set: Vec::new(),
        grid: Vec::new(),
        per_category: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--per-category" {
            args.per_category = true;
            continue;
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--seeds" => {
                args.seeds = value
                    .split(',')
                    .map(|s| s.trim().parse::<u64>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("--seeds {value:?}: {e}"))?;
            }
            "--rooms" => args.rooms = value.parse()?,
            "--params" => args.params = Some(PathBuf::from(value)),
            "--set" => args.set.push(key_value(&value, "--set")?),
            "--grid" => {
                let (k, v) = key_value(&value, "--grid")?;
                args.grid
                    .push((k, v.split(',').map(|s| s.trim().to_owned()).collect()));
            }
            other => return Err(format!("unknown option {other}").into()),
        }
    }
    if args.seeds.contains(&REPORTING_SEED) {
        return Err(
            format!("seed {REPORTING_SEED} is the reporting seed: calibrate on others").into(),
        );
    }
    Ok(args)
}

/// `params` with the dotted parameter `key` set to `value` (a TOML value: `0.9`, `3`,
/// `["cup"]`), validated.
fn with_param(
    params: &SimDetectorParams,
    key: &str,
    value: &str,
) -> Result<SimDetectorParams, Box<dyn Error>> {
    let mut root = toml::Table::try_from(params)?;
    let parsed: toml::Table = toml::from_str(&format!("v = {value}"))
        .map_err(|e| format!("{key}={value}: not a TOML value: {e}"))?;
    let new = parsed.get("v").cloned().ok_or("parsed value")?;
    let mut path = key.split('.').peekable();
    let mut table = &mut root;
    while let Some(part) = path.next() {
        if path.peek().is_none() {
            if !table.contains_key(part) {
                return Err(format!("unknown parameter {key}").into());
            }
            table.insert(part.to_owned(), new);
            break;
        }
        table = table
            .get_mut(part)
            .and_then(toml::Value::as_table_mut)
            .ok_or_else(|| format!("unknown parameter group in {key}"))?;
    }
    let text = toml::to_string(&root)?;
    Ok(SimDetectorParams::from_toml_str(
        &text,
        &format!("{key}={value}"),
    )?)
}

/// Wraps an angle to (−π, π].
fn wrapped(angle: f64) -> f64 {
    let a = (angle + PI).rem_euclid(TAU) - PI;
    if a <= -PI { a + TAU } else { a }
}

/// The original and the upright views of every frame of every session.
fn views(args: &Args) -> Result<(Vec<View>, Vec<View>), Box<dyn Error>> {
    let config = SynthConfig::default();
    let (mut original, mut upright) = (Vec::new(), Vec::new());
    for &seed in &args.seeds {
        for (room, session) in generate_dataset(args.rooms, seed, &config)?
            .into_iter()
            .enumerate()
        {
            let session_seed = session.seed.ok_or("a generated session has its seed")?;
            let gt_original = session.gt_original.ok_or("generated sessions have GT")?;
            let gt_upright = session.gt_upright.ok_or("generated sessions have GT")?;
            let frames = session.frames.iter().zip(gt_original).zip(gt_upright);
            for ((frame, gt_o), gt_u) in frames {
                let truth = frame.truth.as_ref().ok_or("generated frames have truth")?;
                // What the orientation stage would estimate from the noisy gravity; the
                // upright view's content keeps the difference to the true roll.
                let estimated = match frame.gravity {
                    Gravity::InCamera(g) => {
                        ardet_orient::roll_from_gravity(&g, ardet_orient::DEFAULT_MIN_TILT_DEG)
                    }
                    _ => None,
                }
                .unwrap_or(truth.roll_rad);
                let image_id = ((seed * 1000 + room as u64) * 1000 + frame.index) as i64;
                original.push(View {
                    image_id,
                    session_seed,
                    frame_index: frame.index,
                    roll_rad: truth.roll_rad,
                    width: gt_o.width,
                    height: gt_o.height,
                    instances: gt_o.instances,
                });
                upright.push(View {
                    image_id,
                    session_seed,
                    frame_index: frame.index,
                    roll_rad: wrapped(estimated - truth.roll_rad),
                    width: gt_u.width,
                    height: gt_u.height,
                    instances: gt_u.instances,
                });
            }
        }
    }
    Ok((original, upright))
}

/// The COCO ground truth of `views` (categories: all 80; those without GT are skipped).
fn ground_truth(views: &[View]) -> CocoInstances {
    let mut gt = CocoInstances {
        categories: CocoCategory::coco80(),
        ..CocoInstances::default()
    };
    for v in views {
        gt.images.push(CocoImage {
            id: v.image_id,
            width: Some(v.width),
            height: Some(v.height),
            file_name: None,
        });
        for inst in &v.instances {
            gt.annotations.push(CocoAnnotation {
                id: gt.annotations.len() as i64 + 1,
                image_id: v.image_id,
                category_id: i64::from(inst.category.coco_id()),
                bbox: inst.bbox.to_xywh(),
                area: inst.area_px,
                iscrowd: false,
            });
        }
    }
    gt
}

/// Mean score and count of true positives (IoU ≥ 0.5 with a GT box of the same label) and of
/// false positives.
#[derive(Default)]
struct ScoreStats {
    tp: (f64, usize),
    fp: (f64, usize),
}

/// The COCO evaluation of the detector with `params` on `views`, and its score statistics.
fn evaluate(
    params: &SimDetectorParams,
    views: &[View],
    gt: &CocoInstances,
) -> Result<(CocoEval, ScoreStats), Box<dyn Error>> {
    let mut detector = SimDetector::new(params.clone())?;
    let mut dets = Vec::new();
    let mut out = Vec::new();
    let mut stats = ScoreStats::default();
    for v in views {
        let input = SimFrameInput {
            session_seed: v.session_seed,
            frame_index: v.frame_index,
            image_roll_rad: v.roll_rad,
            width: v.width,
            height: v.height,
            instances: &v.instances,
        };
        detector.detect(&input, &mut out);
        for d in &out {
            let tp = v
                .instances
                .iter()
                .any(|g| g.category == d.label && g.bbox.iou(&d.bbox) >= 0.5);
            let slot = if tp { &mut stats.tp } else { &mut stats.fp };
            slot.0 += d.p_l;
            slot.1 += 1;
        }
        dets.extend(out.iter().map(|d| CocoDetection {
            image_id: v.image_id,
            category_id: i64::from(d.label.coco_id()),
            bbox: d.bbox.to_xywh(),
            score: d.p_l,
        }));
    }
    Ok((ardet_eval::evaluate(gt, &dets)?, stats))
}

/// AP, AP50, AP75, APs, APm, APl, AR10, ARs, ARm, ARl (%).
fn metrics(eval: &CocoEval) -> [f64; 10] {
    let s = eval.summary();
    [
        s.ap,
        s.ap50,
        s.ap75,
        s.ap_small,
        s.ap_medium,
        s.ap_large,
        s.ar10,
        s.ar_small,
        s.ar_medium,
        s.ar_large,
    ]
    .map(|x| 100.0 * x)
}

/// Per-category GT count and AP (%), the categories with GT only.
fn per_category(eval: &CocoEval, gt: &CocoInstances) {
    for (k, &id) in eval.category_ids().iter().enumerate() {
        let n = gt
            .annotations
            .iter()
            .filter(|a| a.category_id == id)
            .count();
        if let (Some(ap), Some(c)) = (
            eval.category_ap(k),
            u32::try_from(id).ok().and_then(Category::from_coco_id),
        ) {
            println!("    {:<14} {n:5} GT  AP {:5.2}", c.name(), 100.0 * ap);
        }
    }
}

fn row(label: &str, m: &[f64; 10]) {
    println!(
        "{label:<28} AP {:5.2}  AP50 {:5.2}  AP75 {:5.2}  APs {:5.2}  APm {:5.2}  APl {:5.2}  |  AR10 {:5.2}  ARs {:5.2}  ARm {:5.2}  ARl {:5.2}",
        m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9]
    );
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = parse_args()?;
    let mut params = match &args.params {
        Some(path) => SimDetectorParams::load(path)?,
        None => SimDetectorParams::default(),
    };
    for (k, v) in &args.set {
        params = with_param(&params, k, v)?;
    }
    let start = Instant::now();
    let (original, upright) = views(&args)?;
    let n_inst: usize = original.iter().map(|v| v.instances.len()).sum();
    let rolled = original
        .iter()
        .filter(|v| wrapped(v.roll_rad).abs() > 45f64.to_radians())
        .count();
    println!(
        "calibration data: seeds {:?} x {} rooms, {} frames ({} rolled by more than 45°), {} original-view instances; generated in {:.1} s",
        args.seeds,
        args.rooms,
        original.len(),
        rolled,
        n_inst,
        start.elapsed().as_secs_f64()
    );
    let areas = original
        .iter()
        .flat_map(|v| v.instances.iter().map(|i| i.area_px));
    let (small, medium) = areas.fold((0, 0), |(s, m), a| {
        (
            s + usize::from(a < 32.0 * 32.0),
            m + usize::from((1024.0..9216.0).contains(&a)),
        )
    });
    println!(
        "original-view instances by COCO area: {small} small, {medium} medium, {} large",
        n_inst - small - medium
    );
    let gt_original = ground_truth(&original);
    let gt_upright = ground_truth(&upright);
    println!("target (paper, SSD row): AP {TARGET_AP:5.2}  |  AR10 {TARGET_AR10:5.2}");

    // The Cartesian product of the grids (one point, the parameters as given, without any).
    let mut points: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (key, values) in &args.grid {
        points = points
            .iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut p = p.clone();
                    p.push((key.clone(), v.clone()));
                    p
                })
            })
            .collect();
    }
    let mut best: Option<(f64, String)> = None;
    for point in &points {
        let mut p = params.clone();
        for (k, v) in point {
            p = with_param(&p, k, v)?;
        }
        let name: Vec<String> = point.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let name = if name.is_empty() {
            "as given".to_owned()
        } else {
            name.join(" ")
        };
        let (eval_original, stats) = evaluate(&p, &original, &gt_original)?;
        let m = metrics(&eval_original);
        println!("{name}");
        row("  SSD (original)", &m);
        row(
            "  OC+SSD (upright)",
            &metrics(&evaluate(&p, &upright, &gt_upright)?.0),
        );
        let mean = |(sum, n): (f64, usize)| sum / n.max(1) as f64;
        println!(
            "    original-view scores: {} true positives, mean {:.3}; {} false positives, mean {:.3}",
            stats.tp.1,
            mean(stats.tp),
            stats.fp.1,
            mean(stats.fp)
        );
        if args.per_category {
            per_category(&eval_original, &gt_original);
        }
        // Distance to the target, relative to each target value.
        let d =
            ((m[0] - TARGET_AP) / TARGET_AP).powi(2) + ((m[6] - TARGET_AR10) / TARGET_AR10).powi(2);
        // Only SSD-like points qualify: true positives score higher than false positives on
        // average.
        let ssd_like = mean(stats.tp) > mean(stats.fp);
        if ssd_like && best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, name));
        }
    }
    if let Some((d, name)) = best {
        println!("nearest the target: {name} (relative squared distance {d:.4})");
    }
    println!("total {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
