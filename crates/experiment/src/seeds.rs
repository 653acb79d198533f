//! One seed is not a result: every row's AP over N independent seeds, as a mean and a 95 %
//! interval, and whether each module's gain has the same sign on every seed.
//!
//! The interval is Student's t over the seeds' spread: `mean ± t(0.975, N−1) · s / √N`,
//! with `s` the sample standard deviation of the N per-seed APs (each seed a fresh set of
//! rooms, so the seeds are independent draws of the whole benchmark). With N = 1 there is no
//! interval. A module's gain is *consistent* when it is positive on every seed (or negative
//! on every seed).

use std::fmt::Write as _;

use anyhow::{Result, ensure};
use ardet_eval::report::ReportRow;
use serde_json::json;

/// The two-sided 95 % quantiles `t(0.975, ν)` of Student's t for ν = 1…30 degrees of
/// freedom (the usual table; checked against a numerical integration of the density in the
/// tests); beyond 30 the normal 1.96 is used.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// `t(0.975, ν)`.
pub fn t_975(dof: usize) -> f64 {
    match dof {
        0 => f64::NAN,
        1..=30 => T_975[dof - 1],
        _ => 1.96,
    }
}

/// Mean and 95 % half-width of `values` (half-width NaN for fewer than two values).
pub fn mean_interval(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, t_975(values.len() - 1) * (var / n).sqrt())
}

/// One row over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct RowSpread {
    /// The row's name.
    pub name: String,
    /// AP (%) per seed, in seed order.
    pub ap: Vec<f64>,
    /// Mean AP (%).
    pub mean: f64,
    /// 95 % half-width (%).
    pub half_width: f64,
}

/// A module's gain over the seeds: `row − baseline` AP per seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// What is compared, e.g. `SF: SF+OC+SSD − OC+SSD`.
    pub what: String,
    /// Gain (AP points) per seed.
    pub per_seed: Vec<f64>,
    /// Mean gain and its 95 % half-width.
    pub mean: f64,
    /// 95 % half-width.
    pub half_width: f64,
    /// Positive on every seed, or negative on every seed.
    pub consistent: bool,
}

/// Every row's spread and every module's gain.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedSummary {
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// Per row, in report order.
    pub rows: Vec<RowSpread>,
    /// Per module comparison present among the rows.
    pub gains: Vec<Gain>,
}

/// The module comparisons: (module, row, baseline).
const GAINS: [(&str, &str, &str); 6] = [
    ("OC", "OC+SSD", "SSD"),
    ("SF", "SF+OC+SSD", "OC+SSD"),
    ("OSM", "OSM+OC+SSD", "OC+SSD"),
    ("ALL", "ALL", "SSD"),
    ("SF without OC", "SF+SSD", "SSD"),
    ("OSM without OC", "OSM+SSD", "SSD"),
];

/// Summarises the report rows of each seed (same rows in the same order for every seed).
pub fn summarise_seeds(per_seed: &[(u64, Vec<ReportRow>)]) -> Result<SeedSummary> {
    ensure!(!per_seed.is_empty(), "no seeds");
    let names: Vec<&str> = per_seed[0].1.iter().map(|r| r.name.as_str()).collect();
    for (seed, rows) in per_seed {
        ensure!(
            rows.iter()
                .map(|r| r.name.as_str())
                .eq(names.iter().copied()),
            "seed {seed} ran other rows"
        );
    }
    let ap = |seed: usize, row: usize| 100.0 * per_seed[seed].1[row].summary.ap.max(0.0);
    let rows: Vec<RowSpread> = names
        .iter()
        .enumerate()
        .map(|(r, name)| {
            let ap: Vec<f64> = (0..per_seed.len()).map(|s| ap(s, r)).collect();
            let (mean, half_width) = mean_interval(&ap);
            RowSpread {
                name: (*name).to_owned(),
                ap,
                mean,
                half_width,
            }
        })
        .collect();
    let find = |name: &str| rows.iter().find(|r| r.name == name);
    let gains = GAINS
        .iter()
        .filter_map(|&(module, row, base)| {
            let (a, b) = (find(row)?, find(base)?);
            let per_seed: Vec<f64> = a.ap.iter().zip(&b.ap).map(|(x, y)| x - y).collect();
            let (mean, half_width) = mean_interval(&per_seed);
            Some(Gain {
                what: format!("{module}: {row} − {base}"),
                consistent: per_seed.iter().all(|g| *g > 0.0) || per_seed.iter().all(|g| *g < 0.0),
                per_seed,
                mean,
                half_width,
            })
        })
        .collect();
    Ok(SeedSummary {
        seeds: per_seed.iter().map(|(s, _)| *s).collect(),
        rows,
        gains,
    })
}

impl SeedSummary {
    /// `seeds.json`.
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "seeds": self.seeds,
            "interval": "95 % Student t over the seeds: mean ± t(0.975, N−1)·s/√N",
            "rows": self.rows.iter().map(|r| json!({
                "row": r.name, "ap_per_seed": r.ap, "mean_ap": r.mean,
                "half_width_95": r.half_width,
            })).collect::<Vec<_>>(),
            "gains": self.gains.iter().map(|g| json!({
                "compare": g.what, "per_seed": g.per_seed, "mean": g.mean,
                "half_width_95": g.half_width, "consistent": g.consistent,
            })).collect::<Vec<_>>(),
        })
    }

    /// The printed table: AP mean ± 95 % half-width per row, per seed, and each gain.
    pub fn table(&self) -> String {
        let mut s = format!(
            "AP (%) over {} seeds ({}): mean ± 95 % interval (Student t)\n{:<24} {:>14}",
            self.seeds.len(),
            self.seeds
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            "Configuration",
            "mean ± 95 %"
        );
        for seed in &self.seeds {
            let _ = write!(s, " {:>7}", format!("s{seed}"));
        }
        s.push('\n');
        for r in &self.rows {
            let _ = write!(
                s,
                "{:<24} {:>14}",
                r.name,
                format!("{:.1} ± {:.1}", r.mean, r.half_width)
            );
            for ap in &r.ap {
                let _ = write!(s, " {ap:>7.1}");
            }
            s.push('\n');
        }
        s.push_str("\nModule gains (AP points)\n");
        for g in &self.gains {
            let _ = writeln!(
                s,
                "{:<30} {:>14}  {}",
                g.what,
                format!("{:+.1} ± {:.1}", g.mean, g.half_width),
                if g.consistent {
                    "same sign on every seed"
                } else {
                    "NOT consistent across seeds"
                }
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ from −t to t of Student's t density with ν degrees of freedom (Simpson's rule).
    fn central_mass(t: f64, nu: f64) -> f64 {
        let ln_gamma = |x: f64| -> f64 {
            // Lanczos approximation (g = 7, n = 9), accurate to ~1e-15 for x > 0.5.
            const C: [f64; 9] = [
                0.999_999_999_999_809_9,
                676.520_368_121_885_1,
                -1_259.139_216_722_402_8,
                771.323_428_777_653_1,
                -176.615_029_162_140_6,
                12.507_343_278_686_905,
                -0.138_571_095_265_720_12,
                9.984_369_578_019_572e-6,
                1.505_632_735_149_311_6e-7,
            ];
            let x = x - 1.0;
            let mut a = C[0];
            let t = x + 7.5;
            for (i, c) in C.iter().enumerate().skip(1) {
                a += c / (x + i as f64);
            }
            0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
        };
        let norm = (ln_gamma((nu + 1.0) / 2.0) - ln_gamma(nu / 2.0)).exp()
            / (nu * std::f64::consts::PI).sqrt();
        let f = |x: f64| norm * (1.0 + x * x / nu).powf(-(nu + 1.0) / 2.0);
        let n = 20_000;
        let h = 2.0 * t / n as f64;
        let mut sum = f(-t) + f(t);
        for i in 1..n {
            let x = -t + i as f64 * h;
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
        }
        sum * h / 3.0
    }

    #[test]
    fn the_t_table_holds_95_percent_of_the_density() {
        for nu in 1..=30 {
            let mass = central_mass(t_975(nu), nu as f64);
            // The table has three decimals: its mass is 0.95 to within the rounding.
            assert!((mass - 0.95).abs() < 2e-4, "ν = {nu}: {mass}");
        }
    }

    #[test]
    fn mean_and_interval_by_hand() {
        // 10, 12, 14: mean 12, s = 2, half-width = 4.303 · 2 / √3.
        let (m, h) = mean_interval(&[10.0, 12.0, 14.0]);
        assert_eq!(m, 12.0);
        assert!((h - 4.303 * 2.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!(mean_interval(&[5.0]).1.is_nan());
    }
}
