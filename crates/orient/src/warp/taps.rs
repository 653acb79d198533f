//! The sources of the layouts other than packed RGB8 (spec §5.1.7), each yielding the RGB
//! value of any pixel: built once per warp (the YUV tables) and read by `formats`' loop.

use ardet_core::{Pixels, Plane, YuvCoefficients};

/// The taps of a non-RGB8 source.
// Built once per warp, on the stack: boxing the 5 KB of YUV tables would allocate per frame.
#[allow(clippy::large_enum_variant)]
pub(super) enum SourceTaps<'a> {
    Packed(PackedTaps<'a>),
    Yuv(YuvTaps<'a>),
}

impl<'a> SourceTaps<'a> {
    /// The source of `pixels`.
    pub(super) fn of(pixels: Pixels<'a>) -> Self {
        match pixels {
            Pixels::Packed {
                data,
                stride,
                bytes_per_pixel,
                rgb,
            } => SourceTaps::Packed(PackedTaps {
                data,
                stride,
                bytes_per_pixel,
                rgb,
            }),
            Pixels::Yuv420 { y, u, v, color } => {
                SourceTaps::Yuv(YuvTaps::new(y, u, v, color.coefficients()))
            }
        }
    }
}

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

/// 4:2:0 YUV with any row and pixel strides, converted through tables: `luma[Y]` is
/// `cy·max(Y − y0, 0) + 2^19`, `rv[V]`, `gu[U]`, `gv[V]`, `bu[U]` the chroma terms, so a tap
/// costs one addition per channel and a saturation (the same integers as
/// [`ardet_core::YuvCoefficients::to_rgb`]).
pub(super) struct YuvTaps<'a> {
    pub(super) y: Plane<'a>,
    pub(super) u: Plane<'a>,
    pub(super) v: Plane<'a>,
    pub(super) luma: [i32; 256],
    rv: [i32; 256],
    gu: [i32; 256],
    gv: [i32; 256],
    bu: [i32; 256],
    /// The chroma terms as vectors for the SSE2 kernel: `u_terms[U] = (0, gu, bu, 0)`,
    /// `v_terms[V] = (rv, gv, 0, 0)`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) u_terms: [[i32; 4]; 256],
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) v_terms: [[i32; 4]; 256],
}

impl<'a> YuvTaps<'a> {
    pub(super) fn new(y: Plane<'a>, u: Plane<'a>, v: Plane<'a>, k: YuvCoefficients) -> Self {
        let table = |f: &dyn Fn(i32) -> i32| std::array::from_fn(|i| f(i as i32));
        let (rv, gu, gv, bu): ([i32; 256], [i32; 256], [i32; 256], [i32; 256]) = (
            table(&|v| k.cvr * (v - 128)),
            table(&|u| k.cug * (u - 128)),
            table(&|v| k.cvg * (v - 128)),
            table(&|u| k.cub * (u - 128)),
        );
        YuvTaps {
            y,
            u,
            v,
            luma: table(&|y| (y - k.y0).max(0) * k.cy + (1 << (ardet_core::YUV_SHIFT - 1))),
            rv,
            gu,
            gv,
            bu,
            u_terms: std::array::from_fn(|i| [0, gu[i], bu[i], 0]),
            v_terms: std::array::from_fn(|i| [rv[i], gv[i], 0, 0]),
        }
    }

    /// The RGB of luma `y` with the chroma terms `(rv, gu + gv, bu)`.
    #[inline(always)]
    fn rgb_of(&self, y: u8, (r, g, b): (i32, i32, i32)) -> [u8; 3] {
        let l = self.luma[y as usize];
        let sat = |x: i32| (x >> ardet_core::YUV_SHIFT).clamp(0, 255) as u8;
        [sat(l + r), sat(l + g), sat(l + b)]
    }

    /// The chroma terms of chroma sample `(i, j)`.
    #[inline(always)]
    fn chroma(&self, i: usize, j: usize) -> (i32, i32, i32) {
        let (u, v) = (self.u.at(i, j) as usize, self.v.at(i, j) as usize);
        (self.rv[v], self.gu[u] + self.gv[v], self.bu[u])
    }
}

impl Taps for YuvTaps<'_> {
    #[inline(always)]
    fn rgb(&self, x: usize, y: usize) -> [u8; 3] {
        self.rgb_of(self.y.at(x, y), self.chroma(x / 2, y / 2))
    }

    /// The four taps with the row and column offsets computed once (branch-free: a 2x2 tap
    /// block spans one, two or four chroma samples, and which one is unpredictable under a
    /// rotation).
    #[inline(always)]
    fn quad(&self, x: usize, y: usize, dx: usize, dy: usize) -> [[u8; 3]; 4] {
        let (i0, i1, j0, j1) = (x / 2, (x + dx) / 2, y / 2, (y + dy) / 2);
        let (c00, c10) = (self.chroma(i0, j0), self.chroma(i1, j0));
        let (c01, c11) = (self.chroma(i0, j1), self.chroma(i1, j1));
        let (top, bottom) = (y * self.y.row_stride, (y + dy) * self.y.row_stride);
        let (left, right) = (x * self.y.pixel_stride, (x + dx) * self.y.pixel_stride);
        let luma = |o: usize| self.y.data[o];
        [
            self.rgb_of(luma(top + left), c00),
            self.rgb_of(luma(top + right), c10),
            self.rgb_of(luma(bottom + left), c01),
            self.rgb_of(luma(bottom + right), c11),
        ]
    }
}
