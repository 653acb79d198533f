//! COCO bbox evaluation: `evaluate` and pycocotools' `COCOeval` interface, bit-identical to
//! pycocotools 2.0 (ardet-eval's cross-check).

use std::path::PathBuf;

use ardet_eval::{
    CocoDetection, CocoEval, CocoInstances, CocoSummary, load_results, results_from_json_str,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::f64_out;
use crate::error::{any, input};

/// A ground truth: a path to a COCO instances file, or the parsed dict.
fn ground_truth(py: Python<'_>, gt: &Bound<'_, PyAny>) -> PyResult<CocoInstances> {
    if let Ok(path) = gt.extract::<PathBuf>() {
        return CocoInstances::load(&path).map_err(any);
    }
    if gt.cast::<PyDict>().is_ok() {
        let text: String = py.import("json")?.call_method1("dumps", (gt,))?.extract()?;
        return CocoInstances::from_json_str("<gt dict>", &text).map_err(any);
    }
    Err(input(
        "gt: expected a path to a COCO instances file or its dict",
    ))
}

/// Detections: a path to a COCO results file, or a list of result dicts.
fn detections(py: Python<'_>, dt: &Bound<'_, PyAny>) -> PyResult<Vec<CocoDetection>> {
    if let Ok(path) = dt.extract::<PathBuf>() {
        return load_results(&path).map_err(any);
    }
    if dt.hasattr("__len__")? {
        let text: String = py.import("json")?.call_method1("dumps", (dt,))?.extract()?;
        return results_from_json_str("<dt list>", &text).map_err(any);
    }
    Err(input(
        "dt: expected a path to a COCO results file or a list of {image_id, category_id, bbox, score}",
    ))
}

/// [`ardet_eval::evaluate`], its error naming the results file as `ardet eval` does.
fn evaluate_named(
    gt: &CocoInstances,
    dt: &[CocoDetection],
    dt_source: &Bound<'_, PyAny>,
) -> PyResult<CocoEval> {
    ardet_eval::evaluate(gt, dt).map_err(|e| match dt_source.extract::<PathBuf>() {
        Ok(path) => any(anyhow::Error::new(e).context(path.display().to_string())),
        Err(_) => any(e),
    })
}

fn summary_dict<'py>(py: Python<'py>, s: &CocoSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (key, value) in CocoSummary::KEYS.iter().zip(s.to_array()) {
        d.set_item(*key, value)?;
    }
    Ok(d)
}

/// COCO bbox evaluation of `dt_json_path` against `gt_json_path` (paths, or the parsed
/// ground-truth dict and result list): the 12 summary stats as a dict with `ardet eval
/// --json`'s keys (`AP`, `AP50`, `AP75`, `APs`, `APm`, `APl`, `AR1`, `AR10`, `AR100`, `ARs`,
/// `ARm`, `ARl`), equal to pycocotools' `COCOeval.stats`.
#[pyfunction]
#[pyo3(signature = (gt_json_path, dt_json_path))]
pub fn evaluate<'py>(
    py: Python<'py>,
    gt_json_path: &Bound<'py, PyAny>,
    dt_json_path: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let gt = ground_truth(py, gt_json_path)?;
    let dt = detections(py, dt_json_path)?;
    summary_dict(py, &evaluate_named(&gt, &dt, dt_json_path)?.summary())
}

/// pycocotools' `COCOeval` for `iouType="bbox"`: `evaluate()`, `accumulate()`,
/// `summarize()`, then `stats` and `eval["precision"]` / `eval["recall"]`.
#[pyclass(name = "COCOeval", module = "ardet")]
#[derive(Debug)]
pub struct PyCocoEval {
    gt: CocoInstances,
    dt: Vec<CocoDetection>,
    dt_source: Py<PyAny>,
    result: Option<CocoEval>,
    accumulated: bool,
    #[pyo3(get)]
    stats: Option<Py<PyAny>>,
}

#[pymethods]
impl PyCocoEval {
    #[new]
    #[pyo3(signature = (gt, dt, iou_type="bbox"))]
    fn new(
        py: Python<'_>,
        gt: &Bound<'_, PyAny>,
        dt: &Bound<'_, PyAny>,
        iou_type: &str,
    ) -> PyResult<Self> {
        if iou_type != "bbox" {
            return Err(input(format!(
                "iou_type: only \"bbox\" is supported, got {iou_type:?}"
            )));
        }
        Ok(PyCocoEval {
            gt: ground_truth(py, gt)?,
            dt: detections(py, dt)?,
            dt_source: dt.clone().unbind(),
            result: None,
            accumulated: false,
            stats: None,
        })
    }

    /// Matches detections to ground truth per image and category.
    fn evaluate(&mut self, py: Python<'_>) -> PyResult<()> {
        self.result = Some(evaluate_named(&self.gt, &self.dt, self.dt_source.bind(py))?);
        self.accumulated = false;
        Ok(())
    }

    /// Builds the precision and recall arrays (after `evaluate`).
    fn accumulate(&mut self) -> PyResult<()> {
        if self.result.is_none() {
            return Err(crate::error::ArdetError::new_err(
                "accumulate: call evaluate() first",
            ));
        }
        self.accumulated = true;
        Ok(())
    }

    /// Prints the 12 lines of pycocotools' `summarize()` and sets `stats`.
    fn summarize(&mut self, py: Python<'_>) -> PyResult<()> {
        let r = self.require()?;
        let s = r.summary();
        let text = s.to_pycocotools_text();
        let stats = f64_out(py, s.to_array().to_vec(), &[12])?.unbind();
        py.import("builtins")?
            .call_method1("print", (text.trim_end_matches('\n'),))?;
        self.stats = Some(stats);
        Ok(())
    }

    /// `{"precision": [T, R, K, A, M], "recall": [T, K, A, M], "params": {...}}` as numpy
    /// arrays (after `accumulate`), -1 where a category has no ground truth.
    #[getter]
    fn eval<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.require()?;
        let d = PyDict::new(py);
        let [t, rr, k, a, m] = r.precision_shape();
        d.set_item(
            "precision",
            f64_out(py, r.precision_array().to_vec(), &[t, rr, k, a, m])?,
        )?;
        d.set_item(
            "recall",
            f64_out(py, r.recall_array().to_vec(), &[t, k, a, m])?,
        )?;
        d.set_item("catIds", r.category_ids().to_vec())?;
        Ok(d)
    }

    /// The 12 stats as `evaluate()` returns them.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(py, &self.require()?.summary())
    }
}

impl PyCocoEval {
    fn require(&self) -> PyResult<&CocoEval> {
        match (&self.result, self.accumulated) {
            (Some(r), true) => Ok(r),
            _ => Err(crate::error::ArdetError::new_err(
                "call evaluate() and accumulate() first",
            )),
        }
    }
}
