//! A small deterministic raster renderer for the report's PNG plots.
//!
//! the paper is silent on how to draw; the machine has no fonts and nothing may download at
//! run time, so text uses the public-domain 8x8 bitmap glyphs of the `font8x8` crate (scaled
//! by whole pixels), lines are Bresenham with a square brush, and the `image` crate only
//! encodes the PNG. Everything is integer or plain `f64` arithmetic in a fixed order, so the
//! same rows give the same bytes on every machine.

use std::path::Path;

use crate::error::{Error, Result};

/// RGB colour.
pub(crate) type Rgb = [u8; 3];

pub(crate) const WHITE: Rgb = [255, 255, 255];
pub(crate) const BLACK: Rgb = [0, 0, 0];
pub(crate) const GRID: Rgb = [225, 225, 225];
pub(crate) const DARK: Rgb = [70, 70, 70];

/// Ten distinguishable colours (matplotlib's tab10).
pub(crate) const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// An RGB8 raster.
#[derive(Debug, Clone)]
pub(crate) struct Canvas {
    width: u32,
    height: u32,
    px: Vec<u8>,
}

impl Canvas {
    pub(crate) fn new(width: u32, height: u32) -> Self {
        Canvas {
            width,
            height,
            px: [255u8; 3].repeat(width as usize * height as usize),
        }
    }

    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.px[i..i + 3].copy_from_slice(&c);
    }

    /// Fills `[x0, x1) x [y0, y1)`.
    pub(crate) fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.min(y1)..y0.max(y1) {
            for x in x0.min(x1)..x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }

    /// A rectangle outline, 1 px.
    pub(crate) fn rect_outline(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        self.line(x0, y0, x1, y0, c, 1);
        self.line(x0, y1, x1, y1, c, 1);
        self.line(x0, y0, x0, y1, c, 1);
        self.line(x1, y0, x1, y1, c, 1);
    }

    /// Bresenham line with a `thickness` x `thickness` square brush.
    pub(crate) fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb, thickness: i64) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        let lo = -(thickness - 1) / 2;
        let hi = lo + thickness.max(1);
        loop {
            for oy in lo..hi {
                for ox in lo..hi {
                    self.set(x + ox, y + oy, c);
                }
            }
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Width in pixels of `text` at `scale`.
    pub(crate) fn text_width(text: &str, scale: i64) -> i64 {
        text.chars().count() as i64 * 8 * scale
    }

    /// Draws `text` with its top-left corner at (x, y); non-ASCII characters show as `?`.
    pub(crate) fn text(&mut self, x: i64, y: i64, text: &str, scale: i64, c: Rgb) {
        for (i, ch) in text.chars().enumerate() {
            let glyph = glyph(ch);
            let gx = x + i as i64 * 8 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        let px = gx + col * scale;
                        let py = y + row as i64 * scale;
                        self.fill_rect(px, py, px + scale, py + scale, c);
                    }
                }
            }
        }
    }

    /// Text centred horizontally on `cx`.
    pub(crate) fn text_centered(&mut self, cx: i64, y: i64, text: &str, scale: i64, c: Rgb) {
        self.text(cx - Self::text_width(text, scale) / 2, y, text, scale, c);
    }

    /// Text ending at `x_right`.
    pub(crate) fn text_right(&mut self, x_right: i64, y: i64, text: &str, scale: i64, c: Rgb) {
        self.text(x_right - Self::text_width(text, scale), y, text, scale, c);
    }

    /// Text rotated 90° counter-clockwise (reads bottom to top), centred on `cy`, its glyph
    /// tops at column `x`.
    pub(crate) fn text_vertical(&mut self, x: i64, cy: i64, text: &str, scale: i64, c: Rgb) {
        let len = Self::text_width(text, scale);
        let y_start = cy + len / 2;
        for (i, ch) in text.chars().enumerate() {
            let glyph = glyph(ch);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        // (col, row) -> (row, -col)
                        let px = x + row as i64 * scale;
                        let py = y_start - (i as i64 * 8 + col) * scale;
                        self.fill_rect(px, py - scale, px + scale, py, c);
                    }
                }
            }
        }
    }

    /// Encodes the raster as PNG.
    pub(crate) fn save_png(&self, path: &Path) -> Result<()> {
        let img = image::RgbImage::from_raw(self.width, self.height, self.px.clone()).ok_or_else(
            || Error::Report {
                message: format!("{}: raster buffer of the wrong size", path.display()),
            },
        )?;
        img.save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| Error::Png {
                path: path.to_owned(),
                source,
            })
    }
}

fn glyph(ch: char) -> [u8; 8] {
    let code = if ch.is_ascii() && !ch.is_ascii_control() {
        ch as usize
    } else {
        '?' as usize
    };
    font8x8::legacy::BASIC_LEGACY[code]
}

/// A tick step of 1, 2 or 5 times a power of ten giving at most `max_ticks` intervals up to
/// `max`, and the axis end (a multiple of the step at or above `max`).
pub(crate) fn nice_axis(max: f64, max_ticks: u32) -> (f64, f64) {
    let max = if max.is_finite() && max > 0.0 {
        max
    } else {
        1.0
    };
    let raw = max / f64::from(max_ticks.max(1));
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let end = (max / step).ceil() * step;
    (step, end)
}

/// Tick label with as many decimals as the step needs.
pub(crate) fn tick_label(v: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{v:.0}")
    } else if step >= 0.1 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// A plot area in pixels and the data range it shows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axes {
    pub(crate) left: i64,
    pub(crate) top: i64,
    pub(crate) right: i64,
    pub(crate) bottom: i64,
    pub(crate) x_max: f64,
    pub(crate) y_max: f64,
}

impl Axes {
    pub(crate) fn px_x(&self, x: f64) -> i64 {
        self.left + ((x / self.x_max) * (self.right - self.left) as f64).round() as i64
    }

    pub(crate) fn px_y(&self, y: f64) -> i64 {
        self.bottom - ((y / self.y_max) * (self.bottom - self.top) as f64).round() as i64
    }

    /// Grid lines, ticks and labels on the y axis (0..=y_max by `step`), the frame.
    pub(crate) fn draw_y(&self, c: &mut Canvas, step: f64, label: &str) {
        let n = (self.y_max / step).round() as i64;
        for i in 0..=n {
            let v = i as f64 * step;
            let y = self.px_y(v);
            c.line(self.left, y, self.right, y, GRID, 1);
            c.line(self.left - 4, y, self.left, y, BLACK, 1);
            c.text_right(self.left - 7, y - 4, &tick_label(v, step), 1, BLACK);
        }
        c.text_vertical(12, (self.top + self.bottom) / 2, label, 1, BLACK);
    }

    /// Ticks and labels on the x axis (0..=x_max by `step`).
    pub(crate) fn draw_x(&self, c: &mut Canvas, step: f64, label: &str) {
        let n = (self.x_max / step).round() as i64;
        for i in 0..=n {
            let v = i as f64 * step;
            let x = self.px_x(v);
            c.line(x, self.top, x, self.bottom, GRID, 1);
            c.line(x, self.bottom, x, self.bottom + 4, BLACK, 1);
            c.text_centered(x, self.bottom + 8, &tick_label(v, step), 1, BLACK);
        }
        c.text_centered(
            (self.left + self.right) / 2,
            self.bottom + 24,
            label,
            1,
            BLACK,
        );
    }

    pub(crate) fn frame(&self, c: &mut Canvas) {
        c.rect_outline(self.left, self.top, self.right, self.bottom, BLACK);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_axis_steps() {
        assert_eq!(nice_axis(23.0, 6), (5.0, 25.0));
        assert_eq!(nice_axis(1.0, 5), (0.2, 1.0));
        assert_eq!(nice_axis(0.37, 5), (0.1, 0.4));
        assert_eq!(nice_axis(0.0, 5), (0.2, 1.0));
        assert_eq!(tick_label(0.4, 0.1), "0.4");
        assert_eq!(tick_label(25.0, 5.0), "25");
    }

    #[test]
    fn text_and_lines_touch_the_expected_pixels() {
        let mut c = Canvas::new(40, 20);
        c.text(0, 0, "A", 1, BLACK);
        // 'A' row 0 is 0x0C: columns 2 and 3 set (least significant bit leftmost)
        let at = |c: &Canvas, x: usize, y: usize| c.px[(y * 40 + x) * 3];
        assert_eq!(at(&c, 2, 0), 0);
        assert_eq!(at(&c, 3, 0), 0);
        assert_eq!(at(&c, 1, 0), 255);
        c.line(0, 19, 39, 19, BLACK, 1);
        assert!((0..40).all(|x| at(&c, x, 19) == 0));
        assert_eq!(Canvas::text_width("abc", 2), 48);
    }
}
