//! Writes a synthetic session and the Rust pipeline's results on it as plain text, for the C
//! program `crates/ffi/c/ffi_test.c` (run by `scripts/test-ffi`) to replay through the C ABI
//! and compare.
//!
//! usage: `cargo run -p ardet-ffi --example export_session -- OUT.txt [FRAMES]`
//!
//! The session is `ardet_synth`'s room of seed 11 at 160x120, detections from the simulated
//! detector. Every value the C side passes in is rounded here first as the ABI carries it
//! (poses, intrinsics, gravity, points, boxes and scores as `float`), and the Rust pipeline
//! runs on those rounded values through the public Rust API — so the two must agree to the
//! last bit, and any difference is the ABI's. Numbers are written as the hex of their IEEE
//! bits (`f32`: 8 digits, `f64`: 16), so nothing is lost in the text.
//!
//! Frame 0 also carries the FNV-1a hash of its upright RGB8 image warped from an NV12 test
//! pattern (`nv12_pattern`, the same formula as the C program's), with a 16-byte row padding
//! on Y and 8 on UV.

use std::fmt::Write as _;

use ardet::core::nalgebra::{Isometry3, Point3};
use ardet::orient::Warper;
use ardet::paper::{PaperConfig, paper_pipeline};
use ardet_core::conventions::{column_major, gl_from_cv};
use ardet_core::{
    ArFrame, ArMatrix, BBox, DetectContext, Detection, Detector, Gravity, ImageView, Intrinsics,
    View, YuvColor, from_arcore,
};
use ardet_session::RecordedDetector;

/// Passes the recorded detections on, rounded to `f32` as the ABI carries them, and keeps a
/// copy of what it passed.
struct Rounded<'a> {
    inner: RecordedDetector<'a>,
    passed: Vec<Detection>,
}

impl Detector for Rounded<'_> {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let mut raw = Vec::new();
        self.inner.detect(ctx, &mut raw)?;
        self.passed.clear();
        for d in raw {
            let b = d.bbox;
            let r = |v: f64| v as f32 as f64;
            let rounded = Detection {
                bbox: BBox::new(r(b.x0), r(b.y0), r(b.x1), r(b.y1))?,
                label: d.label,
                p_l: r(d.p_l),
            };
            self.passed.push(rounded);
            out.push(rounded);
        }
        Ok(())
    }
}

/// The NV12 test pattern of a `w x h` frame: `(Y plane, Y stride, UV plane, UV stride)`.
fn nv12_pattern(w: usize, h: usize) -> (Vec<u8>, usize, Vec<u8>, usize) {
    let (y_stride, uv_stride) = (w + 16, w.div_ceil(2) * 2 + 8);
    let mut y = vec![0u8; y_stride * h];
    for r in 0..h {
        for c in 0..w {
            y[r * y_stride + c] = ((3 * c + 5 * r) & 255) as u8;
        }
    }
    let mut uv = vec![0u8; uv_stride * h.div_ceil(2)];
    for r in 0..h.div_ceil(2) {
        for c in 0..w.div_ceil(2) {
            uv[r * uv_stride + 2 * c] = ((7 * c + 11 * r + 40) & 255) as u8;
            uv[r * uv_stride + 2 * c + 1] = ((13 * c + 3 * r + 90) & 255) as u8;
        }
    }
    (y, y_stride, uv, uv_stride)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn h32(out: &mut String, v: f32) {
    let _ = write!(out, " {:08x}", v.to_bits());
}

fn h64(out: &mut String, v: f64) {
    let _ = write!(out, " {:016x}", v.to_bits());
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out_path = args
        .next()
        .ok_or("usage: export_session OUT.txt [FRAMES]")?;
    let frames: usize = args.next().map_or(Ok(24), |s| s.parse())?;

    let mut config = ardet_synth::generate::SynthConfig::default();
    config.render.width = 160;
    config.render.height = 120;
    config.render.images = false;
    config.trajectory.frames = [frames, frames];
    let session = ardet_synth::generate::generate_session(11, &config)?;
    let recorded = ardet_synth::sim_detector::record_session(
        &ardet_synth::sim_detector::SimDetectorParams::default(),
        &session,
        0,
    )?;
    let mut pipeline = paper_pipeline(
        Rounded {
            inner: RecordedDetector::new(&recorded, View::Upright),
            passed: Vec::new(),
        },
        PaperConfig::default(),
    )?;

    let k = session.intrinsics;
    let kr = [k.fx, k.fy, k.cx, k.cy].map(|v| v as f32);
    let intrinsics = Intrinsics::new(
        kr[0] as f64,
        kr[1] as f64,
        kr[2] as f64,
        kr[3] as f64,
        k.width,
        k.height,
    )?;
    let (w, h) = (k.width as usize, k.height as usize);
    let mut text = format!("ardet-ffi-export 1\nframes {}\n", session.frames.len());
    let cv_from_gl = gl_from_cv().inverse();
    let mut warper = Warper::new();
    for (n, f) in session.frames.iter().enumerate() {
        // The pose as ARCore hands it: world_from_camera_gl, column-major, float.
        let gl: Isometry3<f64> = f.world_from_camera * cv_from_gl;
        let pose32 = column_major(&gl.to_homogeneous()).map(|v| v as f32);
        let pose = from_arcore(&pose32.map(f64::from), ArMatrix::Pose)?;
        let g = match f.gravity {
            Gravity::InCamera(g) | Gravity::InWorld(g) => g,
        };
        let g_frame = u32::from(matches!(f.gravity, Gravity::InCamera(_)));
        let g32 = [g.x as f32, g.y as f32, g.z as f32];
        let g64 = ardet::core::nalgebra::Vector3::new(g32[0] as f64, g32[1] as f64, g32[2] as f64);
        let gravity = if g_frame == 1 {
            Gravity::InCamera(g64)
        } else {
            Gravity::InWorld(g64)
        };
        let p32: Vec<[f32; 3]> = f
            .points_in_world
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect();
        let points: Vec<Point3<f64>> = p32
            .iter()
            .map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        let frame = ArFrame::new(intrinsics, pose, gravity)
            .with_index(f.index)
            .with_timestamp_s(f.timestamp_s)
            .with_points(&points);
        let output = pipeline.run(&frame)?;
        let upright = output.upright.ok_or("no upright view")?;

        let _ = write!(text, "frame {}", f.index);
        h64(&mut text, f.timestamp_s);
        text.push_str("\npose");
        pose32.iter().for_each(|&v| h32(&mut text, v));
        text.push_str("\nintrinsics");
        kr.iter().for_each(|&v| h32(&mut text, v));
        let _ = write!(text, " {} {}\ngravity", k.width, k.height);
        g32.iter().for_each(|&v| h32(&mut text, v));
        let _ = write!(text, " {g_frame}\npoints {}\n", p32.len());
        for p in &p32 {
            p.iter().for_each(|&v| h32(&mut text, v));
            text.push('\n');
        }
        let passed = &pipeline.detector.passed;
        let _ = writeln!(text, "dets {}", passed.len());
        for d in passed {
            let b = d.bbox;
            [b.x0, b.y0, b.x1, b.y1]
                .iter()
                .for_each(|&v| h32(&mut text, v as f32));
            let _ = write!(text, " {}", d.label.coco_id());
            h32(&mut text, d.p_l as f32);
            text.push('\n');
        }
        text.push_str("upright");
        h64(&mut text, upright.roll_rad);
        let _ = write!(
            text,
            " {} {}",
            upright.intrinsics.width, upright.intrinsics.height
        );
        let a = upright.upright_from_original.matrix();
        for r in 0..3 {
            for c in 0..3 {
                h64(&mut text, a[(r, c)]);
            }
        }
        let _ = writeln!(text, "\nresults {}", output.detections.len());
        for d in &output.detections {
            let b = d.bbox_in_original(&upright);
            [b.x0, b.y0, b.x1, b.y1]
                .iter()
                .for_each(|&v| h64(&mut text, v));
            let _ = write!(
                text,
                " {} {}",
                d.label.coco_id(),
                u32::from(d.geometry.is_some())
            );
            [d.p, d.p_l, d.p_scale, d.p_map]
                .iter()
                .for_each(|&v| h64(&mut text, v));
            let g = d.geometry.unwrap_or(ardet_core::Geometry {
                loc: Point3::origin(),
                distance_m: 0.0,
                size_m: [0.0; 2],
                n_points: 0,
            });
            [
                g.loc.x,
                g.loc.y,
                g.loc.z,
                g.distance_m,
                g.size_m[0],
                g.size_m[1],
            ]
            .iter()
            .for_each(|&v| h64(&mut text, v));
            let _ = writeln!(text, " {}", g.n_points);
        }
        if n == 0 {
            let (y, ys, uv, uvs) = nv12_pattern(w, h);
            let image =
                ImageView::nv12(&y, ys, &uv, uvs, k.width, k.height, YuvColor::BT601_VIDEO)?;
            let (uw, uh) = (upright.intrinsics.width, upright.intrinsics.height);
            let mut rgb = vec![0u8; 3 * uw as usize * uh as usize];
            warper.warp_into_rgb8(
                &image,
                &upright.upright_from_original,
                uw,
                uh,
                [0; 3],
                &mut rgb,
            )?;
            let _ = writeln!(text, "nv12 {:016x}", fnv1a(&rgb));
        }
    }
    text.push_str("end\n");
    std::fs::write(&out_path, text).map_err(|e| format!("{out_path}: {e}"))?;
    Ok(())
}
