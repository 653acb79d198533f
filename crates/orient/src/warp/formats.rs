//! The layouts other than packed RGB8 (spec §5.1.7): RGBA8, BGRA8 and 4:2:0 YUV, read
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

use super::plan::{Geometry, RowPlan, clamp_tap};
use super::scalar::lerp2;
use super::sink::RowSink;
use super::taps::{SourceTaps, Taps};

impl Geometry<'_> {
    /// Columns `range` of a non-RGB8 source, taps clamped to the image (inside the fast span
    /// the clamp never changes a tap, so one loop serves the span and the border band).
    pub(super) fn fill_taps<S: RowSink>(
        &self,
        taps: &SourceTaps<'_>,
        plan: &RowPlan,
        range: Range<usize>,
        sink: &mut S,
    ) {
        match taps {
            #[cfg(target_arch = "x86_64")]
            SourceTaps::Packed(t)
                if t.bytes_per_pixel == 4 && (t.rgb == [0, 1, 2] || t.rgb == [2, 1, 0]) =>
            {
                // SAFETY: SSE2 is part of the x86_64 baseline.
                unsafe { self.fill_packed4_sse2(t, plan, range, sink) }
            }
            SourceTaps::Packed(t) => self.fill_with(t, plan, range, sink),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: SSE2, the callee's only target feature, is part of the x86_64 baseline.
            SourceTaps::Yuv(t) => unsafe { self.fill_yuv_sse2(t, plan, range, sink) },
            #[cfg(not(target_arch = "x86_64"))]
            SourceTaps::Yuv(t) => self.fill_with(t, plan, range, sink),
        }
    }

    #[inline]
    pub(super) fn fill_with<T: Taps, S: RowSink>(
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
