//! Sessions (synthetic and recorded) and the ablation.

use std::path::{Path, PathBuf};

use ardet_experiment::output::StagedDir;
use ardet_experiment::{AblationOptions, DataSpec, DetectorSpec, Shard, run_ablation};
use ardet_session::Session;
use ardet_synth::depth::DepthConfig;
use ardet_synth::generate::{
    FurnitureSource, SynthConfig, generate_session, room_seed, write_rooms,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{any, input};
use crate::frame::{PyFrame, PyIntrinsics};

/// A session: intrinsics and frames (pose, gravity, points, image, depth), as written by
/// `ardet synth` or `ardet import`.
#[pyclass(name = "Session", module = "ardet", frozen)]
#[derive(Debug)]
pub struct PySession {
    session: Session,
    path: Option<PathBuf>,
}

#[pymethods]
impl PySession {
    /// Intrinsics of the original images.
    #[getter]
    fn intrinsics(&self) -> PyIntrinsics {
        PyIntrinsics(self.session.intrinsics)
    }

    /// The seed that generated it (synthetic sessions), else `None`.
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.session.seed
    }

    /// Where a real recording comes from (`"sunrgbd"`, `"scannet"`), `None` when synthetic.
    #[getter]
    fn dataset(&self) -> Option<String> {
        self.session.dataset.clone()
    }

    /// The folder it was read from, `None` when generated in memory.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// Frame `i` (negative counts from the end) as a `Frame`.
    fn __getitem__(&self, i: isize) -> PyResult<PyFrame> {
        let n = self.session.frames.len() as isize;
        let j = if i < 0 { i + n } else { i };
        if !(0..n).contains(&j) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "frame {i} of a session of {n} frames"
            )));
        }
        let f = &self.session.frames[j as usize];
        PyFrame::from_ar_frame(&f.ar_frame(&self.session.intrinsics).map_err(any)?)
    }

    fn __len__(&self) -> usize {
        self.session.frames.len()
    }

    /// Every frame, in order.
    #[getter]
    fn frames(&self) -> PyResult<Vec<PyFrame>> {
        (0..self.session.frames.len() as isize)
            .map(|i| self.__getitem__(i))
            .collect()
    }

    /// Writes the session to `dir` (session.json, frames.jsonl, images, ground truth).
    fn write(&self, dir: PathBuf) -> PyResult<()> {
        self.session.write(&dir).map_err(any)
    }

    fn __repr__(&self) -> String {
        let k = &self.session.intrinsics;
        format!(
            "Session({} frames, {}x{}{})",
            self.session.frames.len(),
            k.width,
            k.height,
            self.path
                .as_ref()
                .map(|p| format!(", {:?}", p.display().to_string()))
                .unwrap_or_default()
        )
    }
}

/// Reads a session folder (with session.json); `images=False` skips decoding the images.
#[pyfunction]
#[pyo3(signature = (path, *, images=true))]
pub fn read_session(py: Python<'_>, path: PathBuf, images: bool) -> PyResult<PySession> {
    let session = py.detach(|| Session::read(&path, images)).map_err(any)?;
    Ok(PySession {
        session,
        path: Some(path),
    })
}

fn frames_range(frames: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[usize; 2]>> {
    let Some(f) = frames else { return Ok(None) };
    if let Ok(n) = f.extract::<usize>() {
        return Ok(Some([n, n]));
    }
    let (a, b): (usize, usize) = f
        .extract()
        .map_err(|_| input("frames: expected N or (MIN, MAX)"))?;
    Ok(Some([a, b]))
}

#[allow(clippy::too_many_arguments)]
fn synth_config(
    frames: Option<[usize; 2]>,
    images: bool,
    width: u32,
    height: u32,
    depth: bool,
    assets: Option<PathBuf>,
) -> SynthConfig {
    let mut config = SynthConfig::default();
    if let Some(f) = frames {
        config.trajectory.frames = f;
    }
    config.render.width = width;
    config.render.height = height;
    config.render.images = images;
    config.depth = depth.then(|| DepthConfig::quarter_of(width, height));
    if let Some(dir) = assets {
        config.furniture = FurnitureSource::Assets(dir);
    }
    config
}

/// One synthetic session in memory: room `room` of the data set `seed` (the same session
/// `synth(out, rooms=room + 1, seed=seed, ...)` writes to `room_NN`).
#[pyfunction]
#[pyo3(signature = (seed=0, *, room=0, frames=None, images=false, width=640, height=480, depth=false, assets=None))]
#[allow(clippy::too_many_arguments)]
pub fn synth_session(
    py: Python<'_>,
    seed: u64,
    room: usize,
    frames: Option<&Bound<'_, PyAny>>,
    images: bool,
    width: u32,
    height: u32,
    depth: bool,
    assets: Option<PathBuf>,
) -> PyResult<PySession> {
    let config = synth_config(frames_range(frames)?, images, width, height, depth, assets);
    let session = py
        .detach(|| generate_session(room_seed(seed, room), &config))
        .map_err(any)?;
    Ok(PySession {
        session,
        path: None,
    })
}

/// Writes `rooms` synthetic sessions to `out/room_NN` as `ardet synth` does (the folder
/// appears whole, or not at all), and returns their folders.
#[pyfunction]
#[pyo3(signature = (out, *, rooms=12, seed=0, frames=None, images=false, width=640, height=480, depth=false, detections=false, assets=None, force=false))]
#[allow(clippy::too_many_arguments)]
pub fn synth(
    py: Python<'_>,
    out: PathBuf,
    rooms: usize,
    seed: u64,
    frames: Option<&Bound<'_, PyAny>>,
    images: bool,
    width: u32,
    height: u32,
    depth: bool,
    detections: bool,
    assets: Option<PathBuf>,
    force: bool,
) -> PyResult<Vec<PathBuf>> {
    if rooms == 0 {
        return Err(input("rooms: must be at least 1"));
    }
    let inputs: Vec<PathBuf> = assets.iter().cloned().collect();
    let config = synth_config(frames_range(frames)?, images, width, height, depth, assets);
    py.detach(|| -> anyhow::Result<()> {
        let refs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
        let staged = StagedDir::new(&out, force, &refs)?;
        write_rooms(rooms, seed, &config, staged.path(), detections, &|| {})?;
        staged.commit("synth")?;
        Ok(())
    })
    .map_err(any)?;
    Ok((0..rooms)
        .map(|i| out.join(format!("room_{i:02}")))
        .collect())
}

/// The paper's ablation (Tables 1 and 2) as `ardet ablation` runs it, written to `out`
/// (whole, or not at all); returns `results.json` as a dict. `from_dir` runs recorded
/// sessions instead of `sessions` synthetic rooms; `detector` is `"sim"`, `"recorded"` or
/// `"onnx:MODEL.onnx"`. `verbose=True` prints the tables.
#[pyfunction]
#[pyo3(signature = (out, *, sessions=12, seed=0, frames=None, from_dir=None, detector="sim", force=false, tide=false, verbose=false, progress=false))]
#[allow(clippy::too_many_arguments)]
pub fn ablation<'py>(
    py: Python<'py>,
    out: PathBuf,
    sessions: usize,
    seed: u64,
    frames: Option<usize>,
    from_dir: Option<PathBuf>,
    detector: &str,
    force: bool,
    tide: bool,
    verbose: bool,
    progress: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let detector: DetectorSpec = detector
        .parse()
        .map_err(|e: String| input(format!("detector: {e}")))?;
    if sessions == 0 {
        return Err(input("sessions: must be at least 1"));
    }
    let options = AblationOptions {
        data: DataSpec {
            sessions,
            seed,
            frames,
            from: from_dir,
            detector,
            ..DataSpec::default()
        },
        shard: Shard::WHOLE,
        seeds: 1,
        list_detections: false,
        tide,
        progress,
    };
    let stdout = py
        .detach(|| -> anyhow::Result<String> {
            let staged = StagedDir::new(&out, force, &options.data.input_paths())?;
            let outcome = run_ablation(&options, staged.path())?;
            staged.commit("ablation")?;
            Ok(outcome.stdout)
        })
        .map_err(any)?;
    if verbose {
        py.import("builtins")?
            .call_method1("print", (stdout.trim_end_matches('\n'),))?;
    }
    let text = std::fs::read_to_string(out.join("results.json")).map_err(|e| {
        any(anyhow::anyhow!(
            "{}: {e}",
            out.join("results.json").display()
        ))
    })?;
    let _ = PyDict::new(py);
    py.import("json")?.call_method1("loads", (text,))
}
