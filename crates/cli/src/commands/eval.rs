//! `ardet eval`: COCO bbox evaluation of a results file against a ground truth.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use ardet_eval::{CocoInstances, CocoSummary, evaluate, load_results};

/// Options of `ardet eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Ground truth: a COCO instances file (images, annotations, categories).
    #[arg(long, value_name = "GT.json")]
    pub gt: PathBuf,
    /// Detections: a COCO results file `[{image_id, category_id, bbox, score}, ...]`.
    #[arg(long, value_name = "DT.json")]
    pub dt: PathBuf,
    /// Print `{"AP":…,"AP50":…,…,"ARl":…}` (full precision) instead of the 12 summary lines.
    #[arg(long)]
    pub json: bool,
}

/// Evaluates and prints to stdout.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let summary = summary_of(args)?;
    let mut out = std::io::stdout().lock();
    write!(out, "{}", render(&summary, args.json))?;
    Ok(())
}

fn summary_of(args: &Args) -> anyhow::Result<CocoSummary> {
    let gt = CocoInstances::load(&args.gt)?;
    let dets = load_results(&args.dt)?;
    let eval = evaluate(&gt, &dets).with_context(|| args.dt.display().to_string())?;
    Ok(eval.summary())
}

fn render(summary: &CocoSummary, json: bool) -> String {
    if json {
        format!("{}\n", summary.to_json_string())
    } else {
        summary.to_pycocotools_text()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write fixture");
        p
    }

    const GT: &str = r#"{"images":[{"id":1},{"id":2}],
        "annotations":[{"id":1,"image_id":1,"category_id":1,"bbox":[0,0,10,10],"area":100,"iscrowd":0},
                       {"id":2,"image_id":2,"category_id":1,"bbox":[0,0,100,100],"area":10000,"iscrowd":0}],
        "categories":[{"id":1,"name":"person"}]}"#;

    #[test]
    fn prints_summary_lines_and_json() -> anyhow::Result<()> {
        let dir = tempfile::tempdir()?;
        let gt = write(dir.path(), "gt.json", GT);
        let dt = write(
            dir.path(),
            "dt.json",
            r#"[{"image_id":1,"category_id":1,"bbox":[0,0,10,10],"score":0.9},
                {"image_id":2,"category_id":1,"bbox":[500,500,100,100],"score":0.8}]"#,
        );
        let args = Args {
            gt,
            dt,
            json: false,
        };
        let s = summary_of(&args)?;
        let text = render(&s, false);
        assert_eq!(text.lines().count(), 12);
        // one of two found, perfect precision up to recall .5: AP = 51/101 · 1/(1+ε)
        assert!(text.starts_with(
            " Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 0.505\n"
        ));
        assert!(text.contains(
            " Average Recall     (AR) @[ IoU=0.50:0.95 | area= large | maxDets=100 ] = 0.000\n"
        ));
        let json = render(&s, true);
        let back: CocoSummary = serde_json::from_str(&json)?;
        assert_eq!(back, s);
        assert!(json.starts_with("{\"AP\":0.50495049504950"));
        Ok(())
    }

    #[test]
    fn errors_name_the_file() -> anyhow::Result<()> {
        let dir = tempfile::tempdir()?;
        let gt = write(dir.path(), "gt.json", GT);
        let dt = write(
            dir.path(),
            "dt.json",
            r#"[{"image_id":9,"category_id":1,"bbox":[0,0,10,10],"score":0.9}]"#,
        );
        let err = summary_of(&Args {
            gt: gt.clone(),
            dt: dt.clone(),
            json: false,
        })
        .map(|_| ())
        .map_err(|e| format!("{e:#}"));
        let msg = err.err().unwrap_or_default();
        assert!(
            msg.contains("dt.json: results[0].image_id: image 9"),
            "{msg}"
        );
        let bad = write(
            dir.path(),
            "bad.json",
            r#"[{"image_id":1,"category_id":1,"bbox":[0,0,-1,10],"score":0.9}]"#,
        );
        let err = summary_of(&Args {
            gt,
            dt: bad,
            json: false,
        })
        .map(|_| ())
        .map_err(|e| format!("{e:#}"));
        let msg = err.err().unwrap_or_default();
        assert!(msg.contains("bad.json: [0].bbox: negative size"), "{msg}");
        Ok(())
    }
}
