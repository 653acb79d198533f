//! Log-log scatter panels of estimated against true values, for `ardet study sizes`
//! (estimated vs true object size, one colour per estimator).

use std::path::Path;

use super::legend;
use super::plot::{BLACK, Canvas, DARK, GRID, PALETTE};
use crate::error::{Error, Result};

/// The ±10 % band's colour.
const BAND: [u8; 3] = [170, 170, 170];

/// Width and height of one panel of [`write_log_scatter`]'s PNG (panels sit side by side).
pub const SCATTER_PANEL_SIZE: (u32, u32) = (520, 560);

/// One panel: a title and named series of `(true, estimated)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPanel {
    /// Panel title, e.g. `height`.
    pub title: String,
    /// The series, one colour each (in order, matplotlib's tab10).
    pub series: Vec<ScatterSeries>,
}

/// One named set of `(x, y)` points; both must be finite and `> 0` (the axes are
/// logarithmic).
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterSeries {
    /// Legend label.
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// Writes `panels` side by side to `path` (PNG, deterministic bytes): each a log-log plot of
/// `y` against `x` over `[range.0, range.1]` on both axes, with the diagonal `y = x` and the
/// ±10 % band around it, a 5x5 px square per point and a legend.
///
/// Points outside the range are clamped to its border and drawn hollow, so none is lost.
pub fn write_log_scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    range: (f64, f64),
    panels: &[ScatterPanel],
) -> Result<()> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(Error::Report {
            message: format!("scatter range ({lo}, {hi}) must be finite with 0 < lo < hi"),
        });
    }
    for s in panels.iter().flat_map(|p| &p.series) {
        if let Some(&(x, y)) = s
            .points
            .iter()
            .find(|(x, y)| !(x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0))
        {
            return Err(Error::Report {
                message: format!(
                    "series {:?}: point ({x}, {y}) is not finite and > 0",
                    s.name
                ),
            });
        }
    }
    let (pw, ph) = SCATTER_PANEL_SIZE;
    let n = panels.len().max(1) as u32;
    let mut c = Canvas::new(pw * n, ph + 40);
    c.text_centered(i64::from(pw * n) / 2, 10, title, 2, BLACK);
    let (llo, lhi) = (lo.log10(), hi.log10());
    for (i, panel) in panels.iter().enumerate() {
        let x_off = i64::from(pw) * i as i64;
        let (left, top) = (x_off + 70, 80);
        let (right, bottom) = (x_off + i64::from(pw) - 20, i64::from(ph) - 40);
        let px = |v: f64| {
            let t = (v.clamp(lo, hi).log10() - llo) / (lhi - llo);
            (
                left + (t * (right - left) as f64).round() as i64,
                bottom - (t * (bottom - top) as f64).round() as i64,
            )
        };
        c.text_centered((left + right) / 2, 44, &panel.title, 2, BLACK);
        // Decade and 2x/5x grid lines with labels.
        let mut decade = 10f64.powf(llo.floor());
        while decade <= hi * 1.000_001 {
            for m in [1.0, 2.0, 5.0] {
                let v = decade * m;
                if v < lo * 0.999_999 || v > hi * 1.000_001 {
                    continue;
                }
                let (x, y) = (px(v).0, px(v).1);
                c.line(x, top, x, bottom, GRID, 1);
                c.line(left, y, right, y, GRID, 1);
                let label = if v >= 1.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v}")
                };
                c.text_centered(x, bottom + 8, &label, 1, BLACK);
                c.text_right(left - 7, y - 4, &label, 1, BLACK);
            }
            decade *= 10.0;
        }
        // y = x and the ±10 % band.
        // Each line from where `y = f·x` enters the square to where it leaves it.
        for (f, colour, thickness) in [(1.1, BAND, 1), (1.0 / 1.1, BAND, 1), (1.0, DARK, 2)] {
            let (x_in, x_out) = (lo.max(lo / f), hi.min(hi / f));
            let (xa, xb) = (px(x_in).0, px(x_out).0);
            let (ya, yb) = (px(x_in * f).1, px(x_out * f).1);
            c.line(xa, ya, xb, yb, colour, thickness);
        }
        let mut entries = Vec::new();
        for (k, s) in panel.series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            for &(x, y) in &s.points {
                let (cx, _) = px(x);
                let (_, cy) = px(y);
                let clamped = x < lo || x > hi || y < lo || y > hi;
                if clamped {
                    c.rect_outline(cx - 3, cy - 3, cx + 3, cy + 3, colour);
                } else {
                    c.fill_rect(cx - 2, cy - 2, cx + 3, cy + 3, colour);
                }
            }
            entries.push((colour, format!("{} (n={})", s.name, s.points.len())));
        }
        c.rect_outline(left, top, right, bottom, BLACK);
        c.text_centered((left + right) / 2, bottom + 24, x_label, 1, BLACK);
        c.text_vertical(x_off + 12, (top + bottom) / 2, y_label, 1, BLACK);
        legend(&mut c, left + 10, top + 10, &entries);
    }
    c.save_png(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_points_and_ranges_are_errors_and_output_is_deterministic() {
        let dir = tempfile::tempdir().unwrap();
        let panel = |points: Vec<(f64, f64)>| ScatterPanel {
            title: "height".into(),
            series: vec![ScatterSeries {
                name: "paper".into(),
                points,
            }],
        };
        let p = dir.path().join("a.png");
        let bad = write_log_scatter(&p, "t", "x", "y", (0.1, 10.0), &[panel(vec![(0.0, 1.0)])]);
        assert!(bad.unwrap_err().to_string().contains("paper"));
        let bad = write_log_scatter(&p, "t", "x", "y", (1.0, 1.0), &[panel(vec![])]);
        assert!(bad.is_err());
        let good = [panel(vec![(0.5, 0.6), (2.0, 1.9), (50.0, 0.01)])];
        write_log_scatter(&p, "t", "x", "y", (0.1, 10.0), &good).unwrap();
        let q = dir.path().join("b.png");
        write_log_scatter(&q, "t", "x", "y", (0.1, 10.0), &good).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
        let img = image::open(&p).unwrap();
        assert_eq!((img.width(), img.height()), (520, 600));
    }
}
