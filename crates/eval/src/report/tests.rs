use super::*;
use crate::coco::{CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances};
use crate::cocoeval::evaluate;

/// Seven configurations of a small data set whose detections get worse row by row.
fn rows() -> Result<Vec<ReportRow>> {
    let mut annotations = Vec::new();
    let mut images = Vec::new();
    for img in 1..=6i64 {
        images.push(CocoImage {
            id: img,
            width: Some(640),
            height: Some(480),
            file_name: None,
        });
        for j in 0..4i64 {
            let s = [20.0, 60.0, 150.0, 40.0][j as usize];
            annotations.push(CocoAnnotation {
                id: img * 10 + j,
                image_id: img,
                category_id: 62 + j % 2,
                bbox: [10.0 + 150.0 * j as f64, 30.0, s, s],
                area: s * s,
                iscrowd: false,
            });
        }
    }
    let gt = CocoInstances {
        images,
        annotations,
        categories: vec![
            CocoCategory {
                id: 62,
                name: "chair".into(),
                supercategory: None,
            },
            CocoCategory {
                id: 63,
                name: "couch".into(),
                supercategory: None,
            },
        ],
    };
    let names = [
        ("SSD", View::Original),
        ("OC+SSD", View::Upright),
        ("SF+OC+SSD", View::Upright),
        ("OSM+OC+SSD", View::Upright),
        ("ALL", View::Upright),
        ("SF+SSD", View::Original),
        ("OSM+SSD", View::Original),
    ];
    let mut out = Vec::new();
    for (i, (name, frame)) in names.iter().enumerate() {
        let shift = i as f64 * 2.5;
        let dets: Vec<CocoDetection> = gt
            .annotations
            .iter()
            .enumerate()
            .map(|(k, a)| CocoDetection {
                image_id: a.image_id,
                category_id: a.category_id,
                bbox: [a.bbox[0] + shift, a.bbox[1], a.bbox[2], a.bbox[3]],
                score: 1.0 - (k % 7) as f64 * 0.1,
            })
            .chain((1..=6).map(|img| CocoDetection {
                image_id: img,
                category_id: 62,
                bbox: [500.0, 400.0, 30.0, 30.0],
                score: 0.95,
            }))
            .collect();
        let eval = evaluate(&gt, &dets)?;
        let samples = (0..40)
            .map(|k| FactorSample {
                p_scale: (k as f64 * 0.37 + i as f64 * 0.1) % 1.0,
                p_map: if k % 3 == 0 {
                    1.0
                } else {
                    (k as f64 * 0.21) % 1.0
                },
                is_true_positive: k % 4 != 0,
            })
            .collect();
        out.push(ReportRow::from_eval(*name, *frame, &eval).with_samples(samples));
    }
    Ok(out)
}

#[test]
fn tables_contain_every_row_and_paper_row() -> Result<()> {
    let report = Report::new(rows()?)?;
    let t1 = report.table1();
    let t2 = report.table2();
    for r in report.rows() {
        let line = t1
            .lines()
            .find(|l| l.starts_with(&format!("{} ", r.name)))
            .unwrap_or_default();
        assert!(line.contains("ardet"), "table 1 lacks {}:\n{t1}", r.name);
        assert!(line.contains(r.frame.as_str()));
        assert!(line.contains(&format!("{:.1}", 100.0 * r.summary.ap)));
        assert!(
            t2.lines().any(|l| l.starts_with(&format!("{} ", r.name))),
            "table 2 lacks {}",
            r.name
        );
    }
    // the paper's values, from its Tables 1 and 2, on the line after ours
    let lines: Vec<&str> = t1.lines().collect();
    let all = lines
        .iter()
        .position(|l| l.starts_with("ALL "))
        .unwrap_or(0);
    assert!(lines[all + 1].contains("paper"));
    for v in ["20.4", "26.3", "18.9", "0.78", "19.0", "26.0"] {
        assert!(lines[all + 1].contains(v), "{}", lines[all + 1]);
    }
    let ssd2 = t2
        .lines()
        .skip_while(|l| !l.starts_with("SSD "))
        .nth(1)
        .unwrap_or_default();
    for v in ["24.0", "0.1", "6.3", "17.6"] {
        assert!(ssd2.contains(v), "{ssd2}");
    }
    assert_eq!(
        t1.lines()
            .filter(|l| l.split_whitespace().nth(usize::from(!l.starts_with(' '))) == Some("paper"))
            .count(),
        5
    );
    // header + rule + 7 rows + 5 paper rows
    assert_eq!(t1.lines().count(), 1 + 2 + 7 + 5);
    // aligned: every data line has the same column start for "AP"'s last character
    let widths: Vec<usize> = t1.lines().skip(1).map(|l| l.trim_end().len()).collect();
    assert!(widths.iter().all(|&w| w == widths[0]), "{t1}");
    // undefined numbers print as n/a, paper rows we did not run follow at the end
    let mut undefined = rows()?.remove(5);
    undefined.summary.ap_small = -1.0;
    let only = Report::new(vec![undefined])?;
    let t = only.table1();
    assert!(
        t.lines()
            .any(|l| l.starts_with("SSD ") && l.contains("paper"))
    );
    assert!(
        t.lines().nth(3).is_some_and(|l| l.starts_with("SF+SSD ")),
        "{t}"
    );
    Ok(())
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_default();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png);
    match img {
        Ok(i) => (i.width(), i.height()),
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

#[test]
fn plots_are_pngs_of_the_right_size_and_deterministic() -> Result<()> {
    let report = Report::new(rows()?)?;
    let dir = tempfile::tempdir().map_err(|source| Error::Io {
        path: "tempdir".into(),
        source,
    })?;
    let files = report.write(dir.path().join("a"))?;
    if let Some(keep) = std::env::var_os("ARDET_KEEP_PLOTS") {
        report.write(keep)?;
    }
    assert_eq!(png_size(&files.ap_plot), AP_PLOT_SIZE);
    assert_eq!(png_size(&files.pr_plot), PR_PLOT_SIZE);
    assert_eq!(png_size(&files.p_scale_hist), HIST_PLOT_SIZE);
    assert_eq!(png_size(&files.p_map_hist), HIST_PLOT_SIZE);
    let again = report.write(dir.path().join("b"))?;
    for (x, y) in [
        (&files.ap_plot, &again.ap_plot),
        (&files.pr_plot, &again.pr_plot),
        (&files.p_scale_hist, &again.p_scale_hist),
        (&files.p_map_hist, &again.p_map_hist),
        (&files.results_json, &again.results_json),
    ] {
        assert_eq!(
            std::fs::read(x).ok(),
            std::fs::read(y).ok(),
            "{}",
            x.display()
        );
    }
    // the plots are not blank: every chart has many coloured pixels
    for p in [&files.ap_plot, &files.pr_plot, &files.p_scale_hist] {
        let img = image::open(p).map_err(|source| Error::Png {
            path: p.clone(),
            source,
        })?;
        let rgb = img.to_rgb8();
        let coloured = rgb
            .pixels()
            .filter(|px| px.0 != [255, 255, 255] && px.0[0] != px.0[1])
            .count();
        assert!(
            coloured > 2000,
            "{}: {coloured} coloured pixels",
            p.display()
        );
    }
    Ok(())
}

#[test]
fn results_json_has_rows_and_paper() -> Result<()> {
    let report = Report::new(rows()?)?.with_histogram_row("SF+OC+SSD");
    let v: serde_json::Value =
        serde_json::from_str(&report.to_json_string()).map_err(|source| Error::Json {
            file: "results.json".into(),
            source,
        })?;
    assert_eq!(v["rows"].as_array().map(Vec::len), Some(7));
    assert_eq!(v["rows"][1]["frame"], "upright");
    assert_eq!(v["rows"][0]["summary"]["AP"], report.rows()[0].summary.ap);
    assert_eq!(
        v["rows"][0]["pr_iou50"]["precision"]
            .as_array()
            .map(Vec::len),
        Some(101)
    );
    assert_eq!(v["rows"][0]["hist_p_map"]["true_positives"], 30);
    assert_eq!(v["paper_percent"][4]["table1"][0], 20.4);
    assert_eq!(v["histogram_row"], "SF+OC+SSD");
    Ok(())
}

#[test]
fn bad_rows_are_rejected() -> Result<()> {
    assert!(Report::new(Vec::new()).is_err());
    let mut r = rows()?;
    r[1].name = "SSD".into();
    let err = Report::new(r).map(|_| ()).map_err(|e| e.to_string());
    assert_eq!(
        err,
        Err("report: rows[1]: duplicate name \"SSD\"".to_owned())
    );
    let mut r = rows()?;
    r[2].samples[3].p_map = f64::NAN;
    let err = Report::new(r).map(|_| ()).map_err(|e| e.to_string());
    assert_eq!(
        err,
        Err("report: rows[2] (SF+OC+SSD): samples[3].p_map = NaN is not within [0, 1]".to_owned())
    );
    Ok(())
}
