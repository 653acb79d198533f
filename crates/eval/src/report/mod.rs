//! The ablation report: the paper's Table 1 (AP, AP50, AP75, APs, APm, APl) and Table 2
//! (AR10, ARs, ARm, ARl) with the paper's published rows beside ours, a results JSON, and PNG
//! plots (AP per configuration, precision–recall at IoU .5, histograms of `p_scale` and
//! `p_map` for true versus false positives).
//!
//! The harness builds one [`ReportRow`] per configuration from its [`CocoEval`] (scored in the
//! row's own image, a [`View`], as the paper does) and the per-detection factors, then calls
//! [`Report::write`].
//!
//! Choices (the paper is silent on the report's format):
//! - numbers are percent, with the paper's decimals (two for APs, one elsewhere); an undefined
//!   COCO number (`-1`, no GT in that size range) prints as `n/a`;
//! - a paper row is printed under ours when the names match exactly; paper rows we did not
//!   run follow at the end;
//! - the histograms use one row's samples — [`Report::with_histogram_row`], by default the
//!   last row that has samples (normally `ALL`, where both factors are live) — with 20 bins on
//!   [0, 1] and each class normalised to fractions so true and false positives compare at a
//!   glance whatever their counts;
//! - sample values must be finite and within [0, 1] (they are probabilities).

mod lines;
mod paper;
pub(crate) mod plot;
mod scatter;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::cocoeval::{CocoEval, CocoSummary, PrCurve};
use crate::error::{Error, Result};
pub use lines::{LINE_PLOT_SIZE, Series, write_line_plot};
pub use paper::{PAPER_ROWS, PaperRow, paper_rows};
use plot::{Axes, BLACK, Canvas, DARK, PALETTE};
pub use scatter::{SCATTER_PANEL_SIZE, ScatterPanel, ScatterSeries, write_log_scatter};

pub use ardet_core::View;

/// The paper's factors of one scored detection, and whether COCO matching (IoU .5) made it a
/// true positive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FactorSample {
    /// Scale likelihood `p_scale` (Eq. 2), 1 when the scale filter is off.
    pub p_scale: f64,
    /// Map probability `p_map` (Eqs. 3–8), 1 when the semantic map is off.
    pub p_map: f64,
    /// Matched a GT at IoU .5.
    pub is_true_positive: bool,
}

/// One configuration of the ablation.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRow {
    /// Configuration name, e.g. `SF+OC+SSD` (matched against the paper's rows).
    pub name: String,
    /// The frame it was scored in.
    pub frame: View,
    /// The 12 COCO numbers (fractions, `-1` undefined).
    pub summary: CocoSummary,
    /// Category-mean precision–recall curve at IoU .5.
    pub pr_iou50: PrCurve,
    /// Per-detection factors for the histograms (may be empty).
    pub samples: Vec<FactorSample>,
}

impl ReportRow {
    /// A row from an evaluation (summary and PR curve at IoU .5), without samples.
    pub fn from_eval(name: impl Into<String>, frame: View, eval: &CocoEval) -> Self {
        ReportRow {
            name: name.into(),
            frame,
            summary: eval.summary(),
            pr_iou50: eval.pr_curve_iou50(),
            samples: Vec::new(),
        }
    }

    /// Sets the per-detection factor samples.
    pub fn with_samples(mut self, samples: Vec<FactorSample>) -> Self {
        self.samples = samples;
        self
    }
}

/// The files [`Report::write`] produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `results.json`.
    pub results_json: PathBuf,
    /// `ap_per_configuration.png` ([`AP_PLOT_SIZE`]).
    pub ap_plot: PathBuf,
    /// `pr_iou50.png` ([`PR_PLOT_SIZE`]).
    pub pr_plot: PathBuf,
    /// `hist_p_scale.png` ([`HIST_PLOT_SIZE`]).
    pub p_scale_hist: PathBuf,
    /// `hist_p_map.png` ([`HIST_PLOT_SIZE`]).
    pub p_map_hist: PathBuf,
}

/// Width and height of the AP bar chart.
pub const AP_PLOT_SIZE: (u32, u32) = (960, 540);
/// Width and height of the precision–recall plot.
pub const PR_PLOT_SIZE: (u32, u32) = (760, 600);
/// Width and height of each histogram.
pub const HIST_PLOT_SIZE: (u32, u32) = (760, 460);
/// Bins of the factor histograms on [0, 1].
pub const HIST_BINS: usize = 20;

/// The ablation's rows, the paper's rows, and what to draw.
#[derive(Debug, Clone)]
pub struct Report {
    rows: Vec<ReportRow>,
    paper: Vec<PaperRow>,
    histogram_row: Option<String>,
    objects: Option<serde_json::Value>,
}

const TABLE1_KEYS: [&str; 6] = ["AP", "AP50", "AP75", "APs", "APm", "APl"];
const TABLE1_DECIMALS: [usize; 6] = [1, 1, 1, 2, 1, 1];
const TABLE2_KEYS: [&str; 4] = ["AR10", "ARs", "ARm", "ARl"];
const TABLE2_DECIMALS: [usize; 4] = [1, 1, 1, 1];

/// Fraction of each class per bin: (true positives, false positives, their counts).
type Histogram = ([f64; HIST_BINS], [f64; HIST_BINS], usize, usize);

impl Report {
    /// A report of `rows`, with the paper's rows ([`PAPER_ROWS`]) beside them.
    ///
    /// Fails on no rows, on two rows with one name, and on a sample that is not a finite
    /// probability.
    pub fn new(rows: Vec<ReportRow>) -> Result<Self> {
        if rows.is_empty() {
            return Err(Error::Report {
                message: "no rows".to_owned(),
            });
        }
        for (i, r) in rows.iter().enumerate() {
            if rows[..i].iter().any(|o| o.name == r.name) {
                return Err(Error::Report {
                    message: format!("rows[{i}]: duplicate name {:?}", r.name),
                });
            }
            for (j, s) in r.samples.iter().enumerate() {
                for (field, v) in [("p_scale", s.p_scale), ("p_map", s.p_map)] {
                    if !(0.0..=1.0).contains(&v) {
                        return Err(Error::Report {
                            message: format!(
                                "rows[{i}] ({}): samples[{j}].{field} = {v} is not within [0, 1]",
                                r.name
                            ),
                        });
                    }
                }
            }
        }
        Ok(Report {
            rows,
            paper: PAPER_ROWS.to_vec(),
            histogram_row: None,
            objects: None,
        })
    }

    /// Replaces the published rows printed beside ours (an empty slice prints ours alone).
    pub fn with_paper(mut self, paper: &[PaperRow]) -> Self {
        self.paper = paper.to_vec();
        self
    }

    /// Takes the histogram samples from the row of this name instead of the last row that
    /// has samples.
    pub fn with_histogram_row(mut self, name: impl Into<String>) -> Self {
        self.histogram_row = Some(name.into());
        self
    }

    /// Adds the object stage's evaluation as the `"objects"` key of `results.json` (absent
    /// when the run had no object stage, so a report without one is unchanged byte for byte).
    pub fn with_objects(mut self, objects: serde_json::Value) -> Self {
        self.objects = Some(objects);
        self
    }

    /// The rows.
    pub fn rows(&self) -> &[ReportRow] {
        &self.rows
    }

    fn paper_for(&self, name: &str) -> Option<&PaperRow> {
        self.paper.iter().find(|p| p.name == name)
    }

    fn render_table(
        &self,
        title: &str,
        keys: &[&str],
        decimals: &[usize],
        paper_values: impl Fn(&PaperRow) -> Vec<f64>,
    ) -> String {
        let mut lines: Vec<Vec<String>> = vec![
            ["Configuration", "Source", "Frame"]
                .iter()
                .map(|s| (*s).to_owned())
                .chain(keys.iter().map(|k| (*k).to_owned()))
                .collect(),
        ];
        let ours = |r: &ReportRow| -> Vec<String> {
            let mut l = vec![
                r.name.clone(),
                "ardet".to_owned(),
                r.frame.as_str().to_owned(),
            ];
            for (k, &d) in keys.iter().zip(decimals) {
                let v = r.summary.get(k).unwrap_or(-1.0);
                l.push(if v < 0.0 {
                    "n/a".to_owned()
                } else {
                    format!("{:.*}", d, 100.0 * v)
                });
            }
            l
        };
        let theirs = |name: &str, p: &PaperRow| -> Vec<String> {
            let mut l = vec![name.to_owned(), "paper".to_owned(), String::new()];
            for (v, &d) in paper_values(p).iter().zip(decimals) {
                l.push(format!("{v:.d$}"));
            }
            l
        };
        for r in &self.rows {
            lines.push(ours(r));
            if let Some(p) = self.paper_for(&r.name) {
                lines.push(theirs("", p));
            }
        }
        for p in &self.paper {
            if !self.rows.iter().any(|r| r.name == p.name) {
                lines.push(theirs(p.name, p));
            }
        }
        let cols = lines[0].len();
        let widths: Vec<usize> = (0..cols)
            .map(|c| {
                lines
                    .iter()
                    .map(|l| l[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = format!("{title}\n");
        let total: usize = widths.iter().sum::<usize>() + 2 * (cols - 1);
        for (i, l) in lines.iter().enumerate() {
            let mut s = String::new();
            for (c, cell) in l.iter().enumerate() {
                if c > 0 {
                    s.push_str("  ");
                }
                if c < 3 {
                    s.push_str(&format!("{cell:<w$}", w = widths[c]));
                } else {
                    s.push_str(&format!("{cell:>w$}", w = widths[c]));
                }
            }
            out.push_str(s.trim_end());
            out.push('\n');
            if i == 0 {
                out.push_str(&"-".repeat(total));
                out.push('\n');
            }
        }
        out
    }

    /// Table 1 (AP metrics, %) as aligned text, the paper's row under each of ours.
    pub fn table1(&self) -> String {
        self.render_table(
            "Table 1: AP metrics (%), COCO bbox; paper = Li et al. ISMAR 2020, Table 1",
            &TABLE1_KEYS,
            &TABLE1_DECIMALS,
            |p| p.table1.to_vec(),
        )
    }

    /// Table 2 (AR metrics, %) as aligned text, the paper's row under each of ours.
    pub fn table2(&self) -> String {
        self.render_table(
            "Table 2: AR metrics (%), COCO bbox; paper = Li et al. ISMAR 2020, Table 2",
            &TABLE2_KEYS,
            &TABLE2_DECIMALS,
            |p| p.table2.to_vec(),
        )
    }

    /// Both tables, separated by a blank line.
    pub fn tables(&self) -> String {
        format!("{}\n{}", self.table1(), self.table2())
    }

    fn histogram_source(&self) -> Option<&ReportRow> {
        match &self.histogram_row {
            Some(name) => self.rows.iter().find(|r| &r.name == name),
            None => self.rows.iter().rev().find(|r| !r.samples.is_empty()),
        }
    }

    fn histogram(samples: &[FactorSample], value: impl Fn(&FactorSample) -> f64) -> Histogram {
        let mut tp = [0usize; HIST_BINS];
        let mut fp = [0usize; HIST_BINS];
        for s in samples {
            let bin = ((value(s) * HIST_BINS as f64) as usize).min(HIST_BINS - 1);
            if s.is_true_positive {
                tp[bin] += 1;
            } else {
                fp[bin] += 1;
            }
        }
        let (n_tp, n_fp) = (tp.iter().sum::<usize>(), fp.iter().sum::<usize>());
        let frac = |c: [usize; HIST_BINS], n: usize| {
            c.map(|x| if n == 0 { 0.0 } else { x as f64 / n as f64 })
        };
        (frac(tp, n_tp), frac(fp, n_fp), n_tp, n_fp)
    }

    /// The results document: every row's summary, PR curve and factor histograms, and the
    /// paper's rows (fractions, as in COCO; the paper's rows in percent as printed).
    pub fn to_json_string(&self) -> String {
        #[derive(Serialize)]
        struct Hist {
            bins: usize,
            true_positives: usize,
            false_positives: usize,
            tp_fraction: Vec<f64>,
            fp_fraction: Vec<f64>,
        }
        #[derive(Serialize)]
        struct Row<'a> {
            name: &'a str,
            frame: View,
            summary: CocoSummary,
            pr_iou50: &'a PrCurve,
            hist_p_scale: Hist,
            hist_p_map: Hist,
        }
        #[derive(Serialize)]
        struct Doc<'a> {
            rows: Vec<Row<'a>>,
            paper_percent: &'a [PaperRow],
            histogram_row: Option<&'a str>,
            #[serde(skip_serializing_if = "Option::is_none")]
            objects: Option<&'a serde_json::Value>,
        }
        let hist = |samples: &[FactorSample], f: fn(&FactorSample) -> f64| {
            let (tp, fp, n_tp, n_fp) = Self::histogram(samples, f);
            Hist {
                bins: HIST_BINS,
                true_positives: n_tp,
                false_positives: n_fp,
                tp_fraction: tp.to_vec(),
                fp_fraction: fp.to_vec(),
            }
        };
        let doc = Doc {
            rows: self
                .rows
                .iter()
                .map(|r| Row {
                    name: &r.name,
                    frame: r.frame,
                    summary: r.summary,
                    pr_iou50: &r.pr_iou50,
                    hist_p_scale: hist(&r.samples, |s| s.p_scale),
                    hist_p_map: hist(&r.samples, |s| s.p_map),
                })
                .collect(),
            paper_percent: &self.paper,
            histogram_row: self.histogram_source().map(|r| r.name.as_str()),
            objects: self.objects.as_ref(),
        };
        serde_json::to_string_pretty(&doc).unwrap_or_default()
    }

    /// Writes `results.json` and the four PNGs into `dir` (created if missing).
    pub fn write(&self, dir: impl AsRef<Path>) -> Result<ReportFiles> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
        let files = ReportFiles {
            results_json: dir.join("results.json"),
            ap_plot: dir.join("ap_per_configuration.png"),
            pr_plot: dir.join("pr_iou50.png"),
            p_scale_hist: dir.join("hist_p_scale.png"),
            p_map_hist: dir.join("hist_p_map.png"),
        };
        std::fs::write(&files.results_json, self.to_json_string()).map_err(|source| Error::Io {
            path: files.results_json.clone(),
            source,
        })?;
        self.ap_plot().save_png(&files.ap_plot)?;
        self.pr_plot().save_png(&files.pr_plot)?;
        self.hist_plot("p_scale", |s| s.p_scale)
            .save_png(&files.p_scale_hist)?;
        self.hist_plot("p_map", |s| s.p_map)
            .save_png(&files.p_map_hist)?;
        Ok(files)
    }

    fn ap_plot(&self) -> Canvas {
        let (w, h) = AP_PLOT_SIZE;
        let mut c = Canvas::new(w, h);
        let values: Vec<(f64, Option<f64>)> = self
            .rows
            .iter()
            .map(|r| {
                (
                    100.0 * r.summary.ap.max(0.0),
                    self.paper_for(&r.name).map(|p| p.table1[0]),
                )
            })
            .collect();
        let max = values
            .iter()
            .flat_map(|(a, b)| [*a, b.unwrap_or(0.0)])
            .fold(0.0, f64::max);
        let (step, end) = plot::nice_axis(max * 1.12, 6);
        let axes = Axes {
            left: 70,
            top: 60,
            right: i64::from(w) - 30,
            bottom: i64::from(h) - 80,
            x_max: 1.0,
            y_max: end,
        };
        c.text_centered(
            i64::from(w) / 2,
            16,
            "AP@[.50:.95] per configuration",
            2,
            BLACK,
        );
        axes.draw_y(&mut c, step, "AP (%)");
        let n = values.len() as i64;
        let group = (axes.right - axes.left) / n.max(1);
        let bar = (group / 3).clamp(4, 60);
        for (i, (r, (ours, paper))) in self.rows.iter().zip(&values).enumerate() {
            let gx = axes.left + i as i64 * group + group / 2;
            let (x_ours, x_paper) = if paper.is_some() {
                (gx - bar, gx)
            } else {
                (gx - bar / 2, gx)
            };
            let y = axes.px_y(*ours);
            c.fill_rect(x_ours, y, x_ours + bar, axes.bottom, PALETTE[0]);
            c.text_centered(x_ours + bar / 2, y - 11, &format!("{ours:.1}"), 1, DARK);
            if let Some(p) = paper {
                let y = axes.px_y(*p);
                c.fill_rect(x_paper, y, x_paper + bar, axes.bottom, PALETTE[1]);
                c.text_centered(x_paper + bar / 2, y - 11, &format!("{p:.1}"), 1, DARK);
            }
            c.text_centered(gx, axes.bottom + 10, &r.name, 1, BLACK);
            c.text_centered(gx, axes.bottom + 24, r.frame.as_str(), 1, DARK);
        }
        axes.frame(&mut c);
        legend(
            &mut c,
            axes.right - 150,
            axes.top + 10,
            &[
                (PALETTE[0], "ardet".to_owned()),
                (PALETTE[1], "paper (Table 1)".to_owned()),
            ],
        );
        c
    }

    fn pr_plot(&self) -> Canvas {
        let (w, h) = PR_PLOT_SIZE;
        let mut c = Canvas::new(w, h);
        let axes = Axes {
            left: 70,
            top: 50,
            right: i64::from(w) - 230,
            bottom: i64::from(h) - 60,
            x_max: 1.0,
            y_max: 1.0,
        };
        c.text_centered(i64::from(w) / 2, 14, "Precision-recall at IoU .5", 2, BLACK);
        axes.draw_y(&mut c, 0.1, "precision (mean over categories)");
        axes.draw_x(&mut c, 0.1, "recall");
        let mut entries = Vec::new();
        for (i, r) in self.rows.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let curve = &r.pr_iou50;
            let pts: Vec<(i64, i64)> = curve
                .recall
                .iter()
                .zip(&curve.precision)
                .map(|(&x, &y)| (axes.px_x(x), axes.px_y(y.max(0.0))))
                .collect();
            for p in pts.windows(2) {
                c.line(p[0].0, p[0].1, p[1].0, p[1].1, color, 2);
            }
            let label = if r.summary.ap50 < 0.0 {
                format!("{} (no GT)", r.name)
            } else {
                format!("{} AP50 {:.1}", r.name, 100.0 * r.summary.ap50)
            };
            entries.push((color, label));
        }
        axes.frame(&mut c);
        legend(&mut c, axes.right + 15, axes.top, &entries);
        c
    }

    fn hist_plot(&self, factor: &str, value: fn(&FactorSample) -> f64) -> Canvas {
        let (w, h) = HIST_PLOT_SIZE;
        let mut c = Canvas::new(w, h);
        let source = self.histogram_source();
        let samples = source.map(|r| r.samples.as_slice()).unwrap_or(&[]);
        let (tp, fp, n_tp, n_fp) = Self::histogram(samples, value);
        let max = tp.iter().chain(&fp).fold(0.0f64, |a, &b| a.max(b));
        let (step, end) = plot::nice_axis(if max > 0.0 { max * 1.1 } else { 1.0 }, 5);
        let axes = Axes {
            left: 70,
            top: 50,
            right: i64::from(w) - 30,
            bottom: i64::from(h) - 60,
            x_max: 1.0,
            y_max: end,
        };
        let title = match source {
            Some(r) => format!("{factor} of true vs false positives ({})", r.name),
            None => format!("{factor}: no samples"),
        };
        c.text_centered(i64::from(w) / 2, 14, &title, 2, BLACK);
        axes.draw_y(&mut c, step, "fraction of class");
        axes.draw_x(&mut c, 0.1, factor);
        for b in 0..HIST_BINS {
            let x0 = axes.px_x(b as f64 / HIST_BINS as f64);
            let x1 = axes.px_x((b + 1) as f64 / HIST_BINS as f64);
            let mid = (x0 + x1) / 2;
            c.fill_rect(x0 + 1, axes.px_y(tp[b]), mid, axes.bottom, PALETTE[2]);
            c.fill_rect(mid, axes.px_y(fp[b]), x1 - 1, axes.bottom, PALETTE[3]);
        }
        axes.frame(&mut c);
        legend(
            &mut c,
            axes.left + 15,
            axes.top + 10,
            &[
                (PALETTE[2], format!("true positives (n={n_tp})")),
                (PALETTE[3], format!("false positives (n={n_fp})")),
            ],
        );
        c
    }
}

/// Colour swatches with labels, one per line, on a white box.
fn legend(c: &mut Canvas, x: i64, y: i64, entries: &[(plot::Rgb, String)]) {
    let width = entries
        .iter()
        .map(|(_, l)| Canvas::text_width(l, 1))
        .max()
        .unwrap_or(0)
        + 36;
    let height = entries.len() as i64 * 16 + 8;
    c.fill_rect(x, y, x + width, y + height, plot::WHITE);
    c.rect_outline(x, y, x + width, y + height, DARK);
    for (i, (color, label)) in entries.iter().enumerate() {
        let ly = y + 6 + i as i64 * 16;
        c.fill_rect(x + 6, ly, x + 22, ly + 10, *color);
        c.text(x + 28, ly + 1, label, 1, BLACK);
    }
}

#[cfg(test)]
mod tests;
