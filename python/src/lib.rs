//! # ardet from Python
//!
//! The PyO3 extension module `ardet._ardet` behind the `ardet` Python package
//! (`pip install ./python`). Everything here is a thin conversion layer: numpy arrays and Python
//! values in, the Rust library's types through, numpy arrays and Python objects out. The Python
//! API is documented in `python/ardet/_ardet.pyi` and `python/README.md`.
//!
//! - `frame.rs`: `Intrinsics`, `Frame` (with `Frame.from_arcore` / `Frame.from_arkit`).
//! - `pipeline.rs`: `Pipeline` (the paper's stages, each switchable, the object stage optional),
//!   its detectors (a Python callable, `OnnxDetector`, or detections passed per frame), the
//!   results (`Detection`, `UprightView`), the map's superpoints, save/load of the state.
//! - `eval.rs`: `evaluate` (the 12 COCO stats with `ardet eval --json`'s keys) and `COCOeval`,
//!   pycocotools' interface over ardet's bit-identical evaluation.
//! - `data.rs`: synthetic sessions (`synth`, `synth_session`), `read_session`, `ablation`.
//!
//! Errors are `ardet.ArdetError` (or its subclass `ardet.InputError` for invalid input) with
//! the message the CLI prints for the same failure.

mod convert;
mod data;
mod error;
mod eval;
mod frame;
mod pipeline;

use pyo3::prelude::*;

/// The extension module. Its contents are re-exported by `ardet/__init__.py`.
#[pymodule]
fn _ardet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ArdetError", py.get_type::<error::ArdetError>())?;
    m.add("InputError", py.get_type::<error::InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<frame::PyIntrinsics>()?;
    m.add_class::<frame::PyFrame>()?;
    m.add_class::<pipeline::PyPipeline>()?;
    m.add_class::<pipeline::PyOnnxDetector>()?;
    m.add_class::<pipeline::PyDetection>()?;
    m.add_class::<pipeline::PyUprightView>()?;
    m.add_class::<eval::PyCocoEval>()?;
    m.add_class::<data::PySession>()?;
    m.add_function(wrap_pyfunction!(eval::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(data::synth, m)?)?;
    m.add_function(wrap_pyfunction!(data::synth_session, m)?)?;
    m.add_function(wrap_pyfunction!(data::read_session, m)?)?;
    m.add_function(wrap_pyfunction!(data::ablation, m)?)?;
    m.add_function(wrap_pyfunction!(pipeline::categories, m)?)?;
    Ok(())
}
