//! The YUV layouts of the fused warp against references: OpenCV 4.13's `cv2.cvtColor`
//! (BT.601 video range, NV12 / NV21 / I420) and the standards' floating-point formulas (the
//! other matrices and ranges, odd sides included), through `tests/reference/yuv_reference.py`.
//!
//! Each case is checked twice: the identity warp of the YUV frame (every pixel converted)
//! against the reference's RGB, and a 30° upright warp into 300x300 of the YUV frame against
//! the same warp of the reference's RGB. Both must be within ±1 grey level; BT.601 video range
//! must equal OpenCV's exactly (its coefficients are OpenCV's).

use std::process::Command;

use ardet::orient::{Canvas, Warper, upright_view};
use ardet_core::nalgebra::{self, Affine2, Isometry3};
use ardet_core::{ImageView, Intrinsics, YuvColor};
use ardet_tests::{Rng, python};

const COLORS: [(&str, YuvColor); 4] = [
    ("bt601_video", YuvColor::BT601_VIDEO),
    ("bt601_full", YuvColor::BT601_FULL),
    ("bt709_video", YuvColor::BT709_VIDEO),
    ("bt709_full", YuvColor::BT709_FULL),
];

struct Case {
    name: String,
    format: &'static str,
    width: u32,
    height: u32,
    color: YuvColor,
    exact: bool,
    raw: Vec<u8>,
}

impl Case {
    fn view(&self) -> ImageView<'_> {
        let (w, h) = (self.width, self.height);
        let (cw, ch) = (w.div_ceil(2) as usize, h.div_ceil(2) as usize);
        let (y, rest) = self.raw.split_at((w * h) as usize);
        match self.format {
            "nv12" => ImageView::nv12(y, w as usize, rest, 2 * cw, w, h, self.color),
            "nv21" => ImageView::nv21(y, w as usize, rest, 2 * cw, w, h, self.color),
            _ => {
                let (u, v) = rest.split_at(cw * ch);
                ImageView::i420(y, w as usize, u, cw, v, cw, w, h, self.color)
            }
        }
        .expect("valid frame")
    }
}

/// A frame whose luma is a smooth ramp with noise and whose chroma spans 0..255, so that both
/// saturation and every interpolation weight occur.
fn frame(rng: &mut Rng, w: u32, h: u32) -> Vec<u8> {
    let (cw, ch) = (w.div_ceil(2) as usize, h.div_ceil(2) as usize);
    let mut raw = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let ramp = (x * 255 / w.max(1) + y * 97 / h.max(1)) as usize;
            raw.push(((ramp + rng.below(40)) % 256) as u8);
        }
    }
    raw.extend((0..2 * cw * ch).map(|_| rng.below(256) as u8));
    raw
}

fn max_diff(a: &[u8], b: &[u8]) -> (u8, usize) {
    assert_eq!(a.len(), b.len());
    let diffs = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y));
    (
        diffs.clone().max().unwrap_or(0),
        diffs.filter(|&d| d > 0).count(),
    )
}

#[test]
fn yuv_warps_match_opencv_and_the_standard_formulas() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut rng = Rng(0x5955_5600);
    let mut cases = Vec::new();
    for format in ["nv12", "nv21", "i420"] {
        for (color_name, color) in COLORS {
            let sizes: &[(u32, u32)] = if color_name == "bt601_video" {
                &[(64, 48), (160, 90)]
            } else {
                &[(64, 48), (33, 17)]
            };
            for &(width, height) in sizes {
                cases.push(Case {
                    name: format!("{format}_{color_name}_{width}x{height}"),
                    format,
                    width,
                    height,
                    color,
                    exact: color_name == "bt601_video",
                    raw: frame(&mut rng, width, height),
                });
            }
        }
    }
    let listing: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| {
            let color = COLORS.iter().find(|(_, k)| *k == c.color).expect("known").0;
            serde_json::json!({"name": c.name, "format": c.format, "width": c.width,
                               "height": c.height, "color": color})
        })
        .collect();
    std::fs::write(
        dir.path().join("cases.json"),
        serde_json::to_vec(&listing).expect("json"),
    )
    .expect("write cases");
    for c in &cases {
        std::fs::write(dir.path().join(format!("{}.yuv", c.name)), &c.raw).expect("write yuv");
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/yuv_reference.py");
    let out = Command::new(python())
        .arg(script)
        .arg(dir.path())
        .output()
        .expect("run the Python reference (scripts/python-env installs it)");
    assert!(
        out.status.success(),
        "yuv_reference.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );

    let mut warper = Warper::new();
    for c in &cases {
        let (w, h) = (c.width, c.height);
        let reference = std::fs::read(dir.path().join(format!("{}.rgb", c.name))).expect("rgb");
        let view = c.view();
        // Identity: every pixel, converted inside the warp.
        let mut got = vec![0u8; (3 * w * h) as usize];
        warper
            .warp_into_rgb8(&view, &Affine2::identity(), w, h, [0; 3], &mut got)
            .expect("warp");
        let (worst, count) = max_diff(&got, &reference);
        let limit = if c.exact { 0 } else { 1 };
        assert!(
            worst <= limit,
            "{}: conversion differs by up to {worst} ({count} values)",
            c.name
        );
        // A 30° upright warp into 300x300 against the same warp of the reference's RGB.
        let k = Intrinsics::new(
            0.8 * w as f64,
            0.8 * w as f64,
            w as f64 / 2.0,
            h as f64 / 2.0,
            w,
            h,
        )
        .expect("intrinsics");
        let upright = upright_view(&k, &Isometry3::identity(), 0.52, Canvas::Expand).expect("view");
        let scale = 300.0 / upright.intrinsics.width.max(upright.intrinsics.height) as f64;
        let a = Affine2::from_matrix_unchecked(
            nalgebra::Matrix3::new(scale, 0.0, 0.0, 0.0, scale, 0.0, 0.0, 0.0, 1.0)
                * upright.upright_from_original.matrix(),
        );
        let rgb_view = ImageView::rgb8(&reference, w, h).expect("rgb view");
        let mut fused = vec![0u8; 3 * 300 * 300];
        let mut two_pass = fused.clone();
        warper
            .warp_into_rgb8(&view, &a, 300, 300, [114; 3], &mut fused)
            .expect("fused warp");
        warper
            .warp_into_rgb8(&rgb_view, &a, 300, 300, [114; 3], &mut two_pass)
            .expect("two-pass warp");
        let (worst, count) = max_diff(&fused, &two_pass);
        assert!(
            worst <= limit,
            "{}: warp differs from convert-then-warp by up to {worst} ({count} values)",
            c.name
        );
    }
}
