//! A line plot of named series, for `ardet sweep` (AP per configuration against a parameter).

use std::path::Path;

use super::legend;
use super::plot::{Axes, BLACK, Canvas, PALETTE, nice_axis};
use crate::error::{Error, Result};

/// Width and height of [`write_line_plot`]'s PNG.
pub const LINE_PLOT_SIZE: (u32, u32) = (860, 520);

/// One named series of `(x, y)` points, drawn in order as a polyline with a dot per point.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// The points; x and y must be finite and `≥ 0` (the axes start at 0).
    pub points: Vec<(f64, f64)>,
}

/// Writes a line plot of `series` to `path` (PNG, [`LINE_PLOT_SIZE`], deterministic bytes).
///
/// Both axes start at 0 and end at a round value above the largest coordinate.
pub fn write_line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    for s in series {
        if let Some(&(x, y)) = s
            .points
            .iter()
            .find(|(x, y)| !(x.is_finite() && y.is_finite() && *x >= 0.0 && *y >= 0.0))
        {
            return Err(Error::Report {
                message: format!(
                    "series {:?}: point ({x}, {y}) is not finite and ≥ 0",
                    s.name
                ),
            });
        }
    }
    let max = |f: fn(&(f64, f64)) -> f64| {
        series
            .iter()
            .flat_map(|s| s.points.iter().map(f))
            .fold(0.0, f64::max)
    };
    let (x_step, x_max) = nice_axis(max(|p| p.0), 8);
    let (y_step, y_max) = nice_axis(max(|p| p.1), 6);
    let (w, h) = LINE_PLOT_SIZE;
    let mut c = Canvas::new(w, h);
    let axes = Axes {
        left: 70,
        top: 50,
        right: i64::from(w) - 200,
        bottom: i64::from(h) - 60,
        x_max,
        y_max,
    };
    c.text_centered(i64::from(w) / 2, 14, title, 2, BLACK);
    axes.draw_y(&mut c, y_step, y_label);
    axes.draw_x(&mut c, x_step, x_label);
    let mut entries = Vec::new();
    for (i, s) in series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(i64, i64)> = s
            .points
            .iter()
            .map(|&(x, y)| (axes.px_x(x), axes.px_y(y)))
            .collect();
        for p in pts.windows(2) {
            c.line(p[0].0, p[0].1, p[1].0, p[1].1, color, 2);
        }
        for &(x, y) in &pts {
            c.fill_rect(x - 3, y - 3, x + 3, y + 3, color);
        }
        entries.push((color, s.name.clone()));
    }
    axes.frame(&mut c);
    legend(&mut c, axes.right + 15, axes.top, &entries);
    c.save_png(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_of_the_declared_size_and_rejects_bad_points() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.png");
        let series = [
            Series {
                name: "ALL".into(),
                points: vec![(0.0, 20.0), (0.01, 18.5), (0.05, 12.0)],
            },
            Series {
                name: "SSD".into(),
                points: vec![(0.0, 8.0), (0.01, 8.0), (0.05, 8.0)],
            },
        ];
        write_line_plot(&path, "AP vs depth noise", "depth noise", "AP (%)", &series).unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), LINE_PLOT_SIZE);
        let bad = [Series {
            name: "x".into(),
            points: vec![(f64::NAN, 1.0)],
        }];
        assert!(write_line_plot(&path, "t", "x", "y", &bad).is_err());
    }
}
