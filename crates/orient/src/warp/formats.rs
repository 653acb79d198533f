//! The layouts other than packed RGB8 (spec §5.1.6): RGBA8, BGRA8 and 4:2:0 YUV, read
//! directly by the same resampling — no intermediate RGB image.
//!
//! Each of the four bilinear taps of an output pixel is read as an RGB value ([`Taps::rgb`]:
//! the packed bytes reordered, or the YUV sample converted by
//! [`ardet_core::YuvCoefficients::to_rgb`] with the chroma of its 2x2 block), then
//! interpolated with the same 7-bit weights and rounding as the RGB8 kernels. So the warp of a
//! YUV frame equals, bit for bit, the RGB8 warp of that frame converted first (a unit test
//! checks it), which for BT.601 video range is `cv2.cvtColor` followed by this warp.
//! Only the taps the output samples are converted: a 1920x1440 ARKit frame warped to 640x640
//! converts `4·640·640` samples instead of `1920·1440`.

use std::ops::Range;

use ardet_core::{Pixels, Plane, YuvCoefficients};

use super::plan::{Geometry, RowPlan, clamp_tap};
use super::scalar::lerp2;
use super::sink::RowSink;

/// A source that yields the RGB value of any pixel inside it.
pub(super) trait Taps {
    /// The RGB value of pixel `(x, y)` (inside the validated image).
    fn rgb(&self, x: usize, y: usize) -> [u8; 3];

    /// The four taps `(x, y)`, `(x + dx, y)`, `(x, y + dy)`, `(x + dx, y + dy)`.
    #[inline(always)]
    fn quad(&self, x: usize, y: usize, dx: usize, dy: usize) -> [[u8; 3]; 4] {
        [
            self.rgb(x, y),
            self.rgb(x + dx, y),
            self.rgb(x, y + dy),
            self.rgb(x + dx, y + dy),
        ]
    }
}

/// RGBA8 / BGRA8 (and any other interleaved layout).
pub(super) struct PackedTaps<'a> {
    pub(super) data: &'a [u8],
    pub(super) stride: usize,
    pub(super) bytes_per_pixel: usize,
    pub(super) rgb: [usize; 3],
}

impl Taps for PackedTaps<'_> {
    #[inline(always)]
    fn rgb(&self, x: usize, y: usize) -> [u8; 3] {
        let o = y * self.stride + x * self.bytes_per_pixel;
        self.rgb.map(|c| self.data[o + c])
    }
}

/// 4:2:0 YUV with any row and pixel strides.
pub(super) struct YuvTaps<'a> {
    pub(super) y: Plane<'a>,
    pub(super) u: Plane<'a>,
    pub(super) v: Plane<'a>,
    pub(super) k: YuvCoefficients,
}

impl Taps for YuvTaps<'_> {
    #[inline(always)]
    fn rgb(&self, x: usize, y: usize) -> [u8; 3] {
        self.k.to_rgb(
            self.y.at(x, y),
            self.u.at(x / 2, y / 2),
            self.v.at(x / 2, y / 2),
        )
    }
}

impl Geometry<'_> {
    /// Columns `range` of a non-RGB8 source, taps clamped to the image (inside the fast span
    /// the clamp never changes a tap, so one loop serves the span and the border band).
    pub(super) fn fill_taps<S: RowSink>(&self, plan: &RowPlan, range: Range<usize>, sink: &mut S) {
        match self.pixels {
            Pixels::Packed {
                data,
                stride,
                bytes_per_pixel,
                rgb,
            } => {
                let taps = PackedTaps {
                    data,
                    stride,
                    bytes_per_pixel,
                    rgb,
                };
                self.fill_with(&taps, plan, range, sink);
            }
            Pixels::Yuv420 { y, u, v, color } => {
                let taps = YuvTaps {
                    y,
                    u,
                    v,
                    k: color.coefficients(),
                };
                self.fill_with(&taps, plan, range, sink);
            }
        }
    }

    #[inline]
    fn fill_with<T: Taps, S: RowSink>(
        &self,
        taps: &T,
        plan: &RowPlan,
        range: Range<usize>,
        sink: &mut S,
    ) {
        for i in range {
            let (x, y) = self.at(plan, i);
            let (xi, wx, dx) = clamp_tap(x, self.width);
            let (yi, wy, dy) = clamp_tap(y, self.height);
            let [tl, tr, bl, br] = taps.quad(xi, yi, dx, dy);
            let lerp = |c: usize| lerp2(tl[c], tr[c], bl[c], br[c], wx, wy);
            sink.put(i, [lerp(0), lerp(1), lerp(2)]);
        }
    }
}
