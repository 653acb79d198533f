//! The axis-aligned fast path of the preprocessing: a separable bilinear resize that
//! reproduces OpenCV's `cv2.resize(INTER_LINEAR)` on 8-bit images (11-bit fixed-point
//! coefficients, the vectorised vertical pass's rounding), used instead of the general fused
//! warp when the frame needs no rotation.
//!
//! Why: the Python references of the shared models preprocess with `cv2.resize`, and a
//! dynamically quantised (int8) model such as `yolo11n_int8_320` moves its scores by up to
//! 0.06 when a tenth of the tensor's values differ by one grey level (measured on
//! `jetson-inference_room_2.jpg`: 0.613 with OpenCV's resize, 0.561 with a generic 8-bit
//! bilinear warp). Matching the reference's arithmetic keeps a Rust detector's scores within
//! the JPEG decoder's own noise of the reference. Rotated frames go through
//! [`ardet_orient::Warper`], which has no such reference.

use ardet_core::ImageView;
use ardet_orient::{Layout, PixelRect, TensorSpec};

use crate::error::{Error, Result};

/// `INTER_RESIZE_COEF_BITS` of OpenCV.
const COEF_BITS: u32 = 11;
/// `1 << COEF_BITS`.
const COEF_ONE: i32 = 1 << COEF_BITS;

/// Source index and the two fixed-point weights of one output coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Tap {
    index: usize,
    next: usize,
    w0: i32,
    w1: i32,
}

/// OpenCV's `resizeGeneric` linear coefficients for `dst` outputs from `src` inputs:
/// `f = (d + 0.5)·(src/dst) − 0.5` in `f32`, `s = ⌊f⌋`, clamped at both edges with the weight
/// moved onto the edge pixel, weights `round((1 − frac)·2048)` and `2048 − that`.
fn taps(dst: usize, src: usize, out: &mut Vec<Tap>) {
    out.clear();
    let scale = 1.0 / (dst as f64 / src as f64);
    for d in 0..dst {
        let mut f = ((d as f64 + 0.5) * scale - 0.5) as f32;
        let mut s = f.floor() as i64;
        f -= s as f32;
        if s < 0 {
            f = 0.0;
            s = 0;
        }
        if s >= src as i64 - 1 {
            f = 0.0;
            s = src as i64 - 1;
        }
        let s = s as usize;
        let w0 = ((1.0 - f) * COEF_ONE as f32).round_ties_even() as i32;
        out.push(Tap {
            index: s,
            next: (s + 1).min(src - 1),
            w0,
            w1: COEF_ONE - w0,
        });
    }
}

/// The buffers of [`Resizer::resize_into_tensor`], kept between frames.
#[derive(Debug, Clone, Default)]
pub(crate) struct Resizer {
    x_taps: Vec<Tap>,
    y_taps: Vec<Tap>,
    /// Two horizontally resized source rows (`3·content width` values each) and their rows.
    rows: [Vec<i32>; 2],
    row_of: [Option<usize>; 2],
    key: Option<(u32, u32, PixelRect)>,
}

impl Resizer {
    fn horizontal(&mut self, slot: usize, image: &ImageView<'_>, y: usize) {
        if self.row_of[slot] == Some(y) {
            return;
        }
        let row = &mut self.rows[slot];
        row.clear();
        if let Some(src) = image.rgb8_row(y as u32) {
            for t in &self.x_taps {
                for c in 0..3 {
                    let a = src[3 * t.index + c] as i32;
                    let b = src[3 * t.next + c] as i32;
                    row.push(a * t.w0 + b * t.w1);
                }
            }
        } else {
            // Other layouts (RGBA, BGRA, YUV): the same sums over each tap's RGB value, so the
            // result is `cv2.resize` of the converted image.
            for t in &self.x_taps {
                let a = image.rgb_at(t.index as u32, y as u32);
                let b = image.rgb_at(t.next as u32, y as u32);
                for c in 0..3 {
                    row.push(a[c] as i32 * t.w0 + b[c] as i32 * t.w1);
                }
            }
        }
        self.row_of[slot] = Some(y);
    }

    /// Resizes the whole `image` into `content` of `spec`'s tensor (pad elsewhere), channel
    /// order, layout and normalisation as `spec` says (`value = spec.normalise(pixel, c)`).
    pub(crate) fn resize_into_tensor(
        &mut self,
        image: &ImageView<'_>,
        content: PixelRect,
        spec: &TensorSpec,
        out: &mut [f32],
    ) -> Result<()> {
        spec.validate()
            .and_then(|()| content.validate("content", spec.width, spec.height))
            .map_err(|source| Error::Preprocess { source })?;
        if Some(out.len()) != spec.len() || content.is_empty() {
            return Err(Error::InvalidConfig {
                field: "input tensor".into(),
                reason: format!(
                    "buffer of {} values for a {}x{} tensor with content {content:?}",
                    out.len(),
                    spec.width,
                    spec.height
                ),
            });
        }
        let key = (image.width(), image.height(), content);
        if self.key != Some(key) {
            taps(
                content.width() as usize,
                image.width() as usize,
                &mut self.x_taps,
            );
            taps(
                content.height() as usize,
                image.height() as usize,
                &mut self.y_taps,
            );
            self.key = Some(key);
        }
        self.row_of = [None, None];
        let (w, h) = (spec.width as usize, spec.height as usize);
        let plane = w * h;
        let at = |x: usize, y: usize, c: usize| match spec.layout {
            Layout::Nchw => c * plane + y * w + x,
            Layout::Nhwc => (y * w + x) * 3 + c,
        };
        let channel = [0, 1, 2].map(|c| spec.channel_order.tensor_channel(c));
        let lut: [[f32; 256]; 3] = [0, 1, 2].map(|tc| {
            let mut t = [0.0f32; 256];
            for (v, slot) in t.iter_mut().enumerate() {
                *slot = spec.normalise(v as u8, tc);
            }
            t
        });
        let pad = [0, 1, 2].map(|tc| lut[tc][spec.pad_value as usize]);
        let (x0, y0, x1, y1) = (
            content.x0 as usize,
            content.y0 as usize,
            content.x1 as usize,
            content.y1 as usize,
        );
        for y in 0..h {
            if !(y0..y1).contains(&y) {
                for x in 0..w {
                    for tc in 0..3 {
                        out[at(x, y, tc)] = pad[tc];
                    }
                }
                continue;
            }
            let tap = self.y_taps[y - y0];
            self.horizontal(0, image, tap.index);
            self.horizontal(1, image, tap.next);
            let (b0, b1) = (tap.w0, tap.w1);
            for x in 0..w {
                if !(x0..x1).contains(&x) {
                    for tc in 0..3 {
                        out[at(x, y, tc)] = pad[tc];
                    }
                    continue;
                }
                for (c, &tc) in channel.iter().enumerate() {
                    let i = 3 * (x - x0) + c;
                    let (s0, s1) = (self.rows[0][i], self.rows[1][i]);
                    // OpenCV's SIMD `VResizeLinearVec_32s8u`: 16-bit high products, then
                    // `(sum + 2) >> 2`, saturated to 0..=255.
                    let v = (((s0 >> 4) * b0) >> 16) + (((s1 >> 4) * b1) >> 16);
                    let pixel = ((v + 2) >> 2).clamp(0, 255) as usize;
                    out[at(x, y, tc)] = lut[tc][pixel];
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taps_follow_opencv_edges() {
        let mut t = Vec::new();
        // 4 -> 2: f = (d + 0.5)·2 − 0.5 = 0.5, 2.5.
        taps(2, 4, &mut t);
        assert_eq!(
            t,
            vec![
                Tap {
                    index: 0,
                    next: 1,
                    w0: 1024,
                    w1: 1024
                },
                Tap {
                    index: 2,
                    next: 3,
                    w0: 1024,
                    w1: 1024
                },
            ]
        );
        // 2 -> 4 upscale: f = −0.25 (clamped to 0), 0.25, 0.75, 1.25 (clamped to the edge).
        taps(4, 2, &mut t);
        assert_eq!(
            t[0],
            Tap {
                index: 0,
                next: 1,
                w0: 2048,
                w1: 0
            }
        );
        assert_eq!(
            t[1],
            Tap {
                index: 0,
                next: 1,
                w0: 1536,
                w1: 512
            }
        );
        assert_eq!(
            t[2],
            Tap {
                index: 0,
                next: 1,
                w0: 512,
                w1: 1536
            }
        );
        assert_eq!(
            t[3],
            Tap {
                index: 1,
                next: 1,
                w0: 2048,
                w1: 0
            }
        );
    }

    #[test]
    fn halving_averages_pixel_pairs_with_opencv_rounding() {
        // A 4x2 image resized to 2x1: each output averages a 2x2 block.
        let pixels: Vec<u8> = [10u8, 20, 30, 40, 50, 60, 70, 81]
            .iter()
            .flat_map(|&v| [v, v, v])
            .collect();
        let image = ImageView::rgb8(&pixels, 4, 2).unwrap();
        let spec = TensorSpec::raw(2, 1);
        let mut out = vec![0.0; 6];
        Resizer::default()
            .resize_into_tensor(&image, PixelRect::full(2, 1), &spec, &mut out)
            .unwrap();
        // Block (10, 20, 50, 60) -> 35; (30, 40, 70, 81) -> 55.25 -> 55.
        assert_eq!(out, vec![35.0, 55.0, 35.0, 55.0, 35.0, 55.0]);
    }

    #[test]
    fn pads_outside_the_content_and_orders_channels() {
        let pixels = [1u8, 2, 3];
        let image = ImageView::rgb8(&pixels, 1, 1).unwrap();
        let spec = TensorSpec::yolox(2);
        let mut out = vec![0.0; 12];
        let content = PixelRect {
            x0: 0,
            y0: 0,
            x1: 1,
            y1: 1,
        };
        Resizer::default()
            .resize_into_tensor(&image, content, &spec, &mut out)
            .unwrap();
        // BGR planes: blue = 3 at the content pixel, 114 elsewhere.
        assert_eq!(&out[0..4], &[3.0, 114.0, 114.0, 114.0]);
        assert_eq!(&out[4..8], &[2.0, 114.0, 114.0, 114.0]);
        assert_eq!(&out[8..12], &[1.0, 114.0, 114.0, 114.0]);
    }
}
