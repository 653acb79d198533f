//! `Pipeline`: the paper's stages over any detector, one frame at a time.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

use ardet::fuse::PaperFuser;
use ardet::map::{MapCapacity, OnlineSemanticMap};
use ardet::objects::{ObjectConfig, ObjectTracker};
use ardet::orient::{GravityOrientation, Warper};
use ardet::paper::{Modules, PaperConfig, paper_pipeline};
use ardet::scale::{GeometrySource, PaperScaleFilter, ScaleDb};
use ardet_core::{
    BBox, Category, DetectContext, Detection, Detector, FrameOutput, FusedDetection, Orientation,
    Pipeline, StageKind, UprightView,
};
use ardet_detect::OnnxDetector;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{f64_array, f64_out, u8_out};
use crate::error::{any, core, input};
use crate::frame::{PyFrame, PyIntrinsics};

type Inner = Pipeline<
    Option<GravityOrientation>,
    PyDetector,
    Option<PaperScaleFilter>,
    Option<OnlineSemanticMap>,
    PaperFuser,
    Option<ObjectTracker>,
>;

/// Where a pipeline's detections come from.
enum PyDetector {
    /// Passed to each `run(frame, detections=...)`, in the upright view's pixels.
    Supplied(Vec<Detection>),
    /// A Python callable `detector(image, upright) -> detections`; `pending` keeps the
    /// exception it raised, re-raised as itself once the pipeline returns.
    Callable {
        function: Py<PyAny>,
        warper: Box<Warper>,
        rgb: Vec<u8>,
        pending: Option<PyErr>,
    },
    /// ardet's ONNX Runtime backend (shared with the `OnnxDetector` object).
    Onnx(Arc<Mutex<OnnxDetector>>),
}

impl Detector for PyDetector {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        match self {
            PyDetector::Supplied(dets) => {
                out.append(dets);
                Ok(())
            }
            PyDetector::Onnx(d) => d
                .lock()
                .map_err(|_| ardet_core::Error::stage(StageKind::Detector, "poisoned lock"))?
                .detect(ctx, out),
            PyDetector::Callable {
                function,
                warper,
                rgb,
                pending,
            } => Python::attach(|py| {
                let result = call_detector(py, function, warper, rgb, ctx, out);
                result.map_err(|e| {
                    let message = e.to_string();
                    *pending = Some(e);
                    ardet_core::Error::stage(StageKind::Detector, message)
                })
            }),
        }
    }
}

/// Warps the frame upright, calls the Python detector and parses what it returns.
fn call_detector(
    py: Python<'_>,
    function: &Py<PyAny>,
    warper: &mut Warper,
    rgb: &mut Vec<u8>,
    ctx: &DetectContext<'_, '_>,
    out: &mut Vec<Detection>,
) -> PyResult<()> {
    let k = ctx.upright.intrinsics;
    let image = match &ctx.frame.image {
        Some(src) => {
            rgb.resize(3 * k.width as usize * k.height as usize, 0);
            warper
                .warp_into_rgb8(
                    src,
                    &ctx.upright.upright_from_original,
                    k.width,
                    k.height,
                    [0, 0, 0],
                    rgb,
                )
                .map_err(any)?;
            Some(u8_out(
                py,
                rgb.clone(),
                &[k.height as usize, k.width as usize, 3],
            )?)
        }
        None => None,
    };
    let upright = PyUprightView(*ctx.upright);
    let returned = function.bind(py).call1((image, upright))?;
    parse_detections(&returned, "detector", out)
}

/// Detections from Python: an `(N, 6)` array `[x0, y0, x1, y1, category_id, score]`, or an
/// iterable of `(x0, y0, x1, y1, label, score)` with `label` a COCO name or id.
fn parse_detections(obj: &Bound<'_, PyAny>, field: &str, out: &mut Vec<Detection>) -> PyResult<()> {
    if obj.hasattr("shape")? {
        let (v, shape) = f64_array(obj, field)?;
        let n = match shape.as_slice() {
            [n, 6] => *n,
            [0] => 0,
            _ => {
                return Err(input(format!(
                    "{field}: expected an (N, 6) array [x0, y0, x1, y1, category_id, score], got shape {shape:?}"
                )));
            }
        };
        for i in 0..n {
            let r = &v[6 * i..6 * i + 6];
            let at = || format!("{field}[{i}]");
            let id = r[4];
            if id.fract() != 0.0 || !(0.0..=u32::MAX as f64).contains(&id) {
                return Err(input(format!(
                    "{}: category id {id} is not a COCO id",
                    at()
                )));
            }
            let label = Category::from_coco_id(id as u32)
                .ok_or_else(|| input(format!("{}: {id} is not a COCO category id", at())))?;
            out.push(detection(at, [r[0], r[1], r[2], r[3]], label, r[5])?);
        }
        return Ok(());
    }
    for (i, item) in obj.try_iter()?.enumerate() {
        let item = item?;
        let at = || format!("{field}[{i}]");
        let (x0, y0, x1, y1, label, score): (f64, f64, f64, f64, Bound<'_, PyAny>, f64) =
            item.extract().map_err(|_| {
                input(format!(
                    "{}: expected (x0, y0, x1, y1, label, score), got {}",
                    at(),
                    item.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
        let label = category(&label).map_err(|e| input(format!("{}: {e}", at())))?;
        out.push(detection(at, [x0, y0, x1, y1], label, score)?);
    }
    Ok(())
}

fn detection(
    at: impl Fn() -> String,
    b: [f64; 4],
    label: Category,
    score: f64,
) -> PyResult<Detection> {
    let bbox = BBox::new(b[0], b[1], b[2], b[3]).map_err(|e| input(format!("{}: {e}", at())))?;
    if !(0.0..=1.0).contains(&score) {
        return Err(input(format!("{}: score {score} is not in [0, 1]", at())));
    }
    Ok(Detection {
        bbox,
        label,
        p_l: score,
    })
}

/// A COCO category from its name (`"chair"`) or id (`62`).
fn category(obj: &Bound<'_, PyAny>) -> PyResult<Category> {
    if let Ok(name) = obj.extract::<String>() {
        return Category::from_name(&name).map_err(core);
    }
    let id: u32 = obj
        .extract()
        .map_err(|_| input("label: expected a COCO category name or id"))?;
    Category::from_coco_id(id)
        .ok_or_else(|| input(format!("label: {id} is not a COCO category id")))
}

/// The 80 COCO categories as `(id, name)` pairs, in ardet's index order.
#[pyfunction]
pub fn categories() -> Vec<(u32, &'static str)> {
    Category::all().map(|c| (c.coco_id(), c.name())).collect()
}

/// The upright virtual camera a frame was detected in (paper §3.1).
#[pyclass(name = "UprightView", module = "ardet", frozen)]
#[derive(Debug, Clone, Copy)]
pub struct PyUprightView(pub UprightView);

#[pymethods]
impl PyUprightView {
    /// The roll `θ` about the optical axis, radians.
    #[getter]
    fn roll_rad(&self) -> f64 {
        self.0.roll_rad
    }
    /// The roll in degrees.
    #[getter]
    fn roll_deg(&self) -> f64 {
        self.0.roll_rad.to_degrees()
    }
    /// `K'` and the canvas size of the virtual camera.
    #[getter]
    fn intrinsics(&self) -> PyIntrinsics {
        PyIntrinsics(self.0.intrinsics)
    }
    /// `A = K'·Rz(θ)·K⁻¹`: original pixels → upright pixels, 3x3.
    #[getter]
    fn upright_from_original<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0.upright_from_original.matrix();
        let v = (0..3)
            .flat_map(|r| (0..3).map(move |c| m[(r, c)]))
            .collect();
        f64_out(py, v, &[3, 3])
    }
    /// `world_from_virtual` as 4x4.
    #[getter]
    fn world_from_virtual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0.world_from_virtual.to_homogeneous();
        let v = (0..4)
            .flat_map(|r| (0..4).map(move |c| m[(r, c)]))
            .collect();
        f64_out(py, v, &[4, 4])
    }
    fn __repr__(&self) -> String {
        let k = &self.0.intrinsics;
        format!(
            "UprightView(roll_deg={:.3}, {}x{})",
            self.0.roll_rad.to_degrees(),
            k.width,
            k.height
        )
    }
}

/// One detection after every stage, with every factor (Eq. 9: `p = p_scale · p_map · p_l`).
#[pyclass(name = "Detection", module = "ardet", frozen, get_all)]
#[derive(Debug, Clone)]
pub struct PyDetection {
    /// `(x0, y0, x1, y1)` in the upright view's pixels.
    pub bbox: (f64, f64, f64, f64),
    /// The same box mapped back to the original image (hull of the rotated corners).
    pub bbox_original: (f64, f64, f64, f64),
    /// COCO category name.
    pub label: &'static str,
    /// COCO category id.
    pub category_id: u32,
    /// The final probability.
    pub p: f64,
    /// The detector's probability.
    pub p_l: f64,
    /// The scale filter's factor (Eq. 2).
    pub p_scale: f64,
    /// The semantic map's factor (Eq. 8).
    pub p_map: f64,
    /// `loc`, world frame, metres, or `None` when the box held too few points.
    pub loc: Option<(f64, f64, f64)>,
    /// `d = ‖loc − c‖`, metres.
    pub distance_m: Option<f64>,
    /// `(D_w, D_h)` of Eq. 1, metres.
    pub size_m: Option<(f64, f64)>,
    /// Points inside the box.
    pub n_points: Option<usize>,
    /// The persistent object's id (object stage), or `None`.
    pub object_id: Option<u64>,
}

impl PyDetection {
    fn new(d: &FusedDetection, upright: &UprightView) -> Self {
        let b = d.bbox;
        let o = d.bbox_in_original(upright);
        PyDetection {
            bbox: (b.x0, b.y0, b.x1, b.y1),
            bbox_original: (o.x0, o.y0, o.x1, o.y1),
            label: d.label.name(),
            category_id: d.label.coco_id(),
            p: d.p,
            p_l: d.p_l,
            p_scale: d.p_scale,
            p_map: d.p_map,
            loc: d.geometry.map(|g| (g.loc.x, g.loc.y, g.loc.z)),
            distance_m: d.geometry.map(|g| g.distance_m),
            size_m: d.geometry.map(|g| (g.size_m[0], g.size_m[1])),
            n_points: d.geometry.map(|g| g.n_points),
            object_id: d.object.map(|o| o.0),
        }
    }
}

#[pymethods]
impl PyDetection {
    /// Every field as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("bbox", self.bbox)?;
        d.set_item("bbox_original", self.bbox_original)?;
        d.set_item("label", self.label)?;
        d.set_item("category_id", self.category_id)?;
        d.set_item("p", self.p)?;
        d.set_item("p_l", self.p_l)?;
        d.set_item("p_scale", self.p_scale)?;
        d.set_item("p_map", self.p_map)?;
        d.set_item("loc", self.loc)?;
        d.set_item("distance_m", self.distance_m)?;
        d.set_item("size_m", self.size_m)?;
        d.set_item("n_points", self.n_points)?;
        d.set_item("object_id", self.object_id)?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "Detection({} p={:.4} p_l={:.4} p_scale={:.4} p_map={:.4} bbox=({:.1}, {:.1}, {:.1}, {:.1}))",
            self.label,
            self.p,
            self.p_l,
            self.p_scale,
            self.p_map,
            self.bbox.0,
            self.bbox.1,
            self.bbox.2,
            self.bbox.3
        )
    }
}

/// An ONNX detector (YOLOX, Ultralytics, TF SSD layouts) run by ONNX Runtime 1.31, which is
/// loaded from `ORT_DYLIB_PATH` or found where pip installed `onnxruntime`.
#[pyclass(name = "OnnxDetector", module = "ardet", frozen)]
pub struct PyOnnxDetector {
    inner: Arc<Mutex<OnnxDetector>>,
    path: PathBuf,
}

#[pymethods]
impl PyOnnxDetector {
    #[new]
    #[pyo3(signature = (model_path, *, score_threshold=None))]
    fn new(model_path: PathBuf, score_threshold: Option<f32>) -> PyResult<Self> {
        let mut builder = OnnxDetector::builder();
        if let Some(t) = score_threshold {
            builder = builder.with_score_threshold(t).map_err(any)?;
        }
        let detector = builder.commit_from_file(&model_path).map_err(any)?;
        Ok(PyOnnxDetector {
            inner: Arc::new(Mutex::new(detector)),
            path: model_path,
        })
    }

    /// The model file.
    #[getter]
    fn model_path(&self) -> PathBuf {
        self.path.clone()
    }

    fn __repr__(&self) -> String {
        format!("OnnxDetector({:?})", self.path.display().to_string())
    }
}

impl std::fmt::Debug for PyOnnxDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxDetector")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

struct State {
    pipeline: Inner,
    output: FrameOutput,
    modules: Modules,
}

/// The paper's pipeline (orientation correction, scale filter, semantic map, Eq. 9), each
/// stage switchable, optionally followed by the object stage (persistent 3D objects).
#[pyclass(name = "Pipeline", module = "ardet", frozen)]
pub struct PyPipeline {
    state: Mutex<State>,
}

impl std::fmt::Debug for PyPipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline").finish_non_exhaustive()
    }
}

impl PyPipeline {
    /// A pipeline is used by one caller at a time: a second thread, or its own detector
    /// calling back into it, gets an error rather than a deadlock.
    fn lock(&self) -> PyResult<MutexGuard<'_, State>> {
        self.state.try_lock().map_err(|e| match e {
            TryLockError::WouldBlock => crate::error::ArdetError::new_err(
                "the pipeline is busy: another thread is running it, or its own detector called back into it",
            ),
            TryLockError::Poisoned(_) => {
                crate::error::ArdetError::new_err("the pipeline panicked earlier and is unusable")
            }
        })
    }
}

fn build_detector(py: Python<'_>, detector: Option<&Bound<'_, PyAny>>) -> PyResult<PyDetector> {
    let Some(d) = detector else {
        return Ok(PyDetector::Supplied(Vec::new()));
    };
    if let Ok(onnx) = d.cast::<PyOnnxDetector>() {
        return Ok(PyDetector::Onnx(onnx.get().inner.clone()));
    }
    if let Ok(path) = d.extract::<PathBuf>()
        && !d.is_callable()
    {
        let det = OnnxDetector::from_file(&path).map_err(any)?;
        return Ok(PyDetector::Onnx(Arc::new(Mutex::new(det))));
    }
    if d.is_callable() {
        return Ok(PyDetector::Callable {
            function: d.clone().unbind(),
            warper: Box::new(Warper::new()),
            rgb: Vec::new(),
            pending: None,
        });
    }
    let _ = py;
    Err(input(
        "detector: expected None (detections passed to run), a callable \
         detector(image, upright) -> detections, an OnnxDetector or a path to an .onnx model",
    ))
}

#[pymethods]
impl PyPipeline {
    #[new]
    #[pyo3(signature = (detector=None, *, orientation=true, scale_filter=true, semantic_map=true, objects=false, rescore_objects=false, scale_db=None, geometry="points", max_superpoints=None, max_objects=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        detector: Option<&Bound<'_, PyAny>>,
        orientation: bool,
        scale_filter: bool,
        semantic_map: bool,
        objects: bool,
        rescore_objects: bool,
        scale_db: Option<PathBuf>,
        geometry: &str,
        max_superpoints: Option<usize>,
        max_objects: Option<usize>,
    ) -> PyResult<Self> {
        let modules = Modules {
            orientation,
            scale_filter,
            semantic_map,
        };
        let mut config = PaperConfig {
            modules,
            ..PaperConfig::default()
        };
        if let Some(path) = &scale_db {
            config.scale_db = ScaleDb::from_toml_file(path).map_err(any)?;
        }
        config.scale_filter.geometry = geometry
            .parse::<GeometrySource>()
            .map_err(|e| input(format!("geometry: {e}")))?;
        if let Some(n) = max_superpoints {
            config.map.capacity = MapCapacity::Bounded { max_superpoints: n };
        }
        if (rescore_objects || max_objects.is_some()) && !objects {
            return Err(input(
                "rescore_objects and max_objects need objects=True (the object stage)",
            ));
        }
        let tracker = if objects {
            let oc = ObjectConfig {
                rescore: rescore_objects,
                max_objects,
                ..ObjectConfig::with_scales(config.scale_db.table().clone())
            };
            Some(ObjectTracker::new(oc).map_err(any)?)
        } else {
            None
        };
        let detector = build_detector(py, detector)?;
        let pipeline = paper_pipeline(detector, config)
            .map_err(any)?
            .with_objects(tracker);
        Ok(PyPipeline {
            state: Mutex::new(State {
                pipeline,
                output: FrameOutput::default(),
                modules,
            }),
        })
    }

    /// Runs every stage on `frame` and returns its detections, in detector order. Without a
    /// detector, pass this frame's detections in the upright view's pixels (see `upright`):
    /// an `(N, 6)` array `[x0, y0, x1, y1, category_id, score]` or `(x0, y0, x1, y1, label,
    /// score)` tuples.
    #[pyo3(signature = (frame, detections=None))]
    fn run(
        &self,
        py: Python<'_>,
        frame: &PyFrame,
        detections: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PyDetection>> {
        let mut guard = self.lock()?;
        let state = &mut *guard;
        let ar = frame.ar_frame()?;
        match (&mut state.pipeline.detector, detections) {
            (PyDetector::Supplied(buf), Some(d)) => {
                buf.clear();
                parse_detections(d, "detections", buf)?;
            }
            (PyDetector::Supplied(buf), None) => buf.clear(),
            (_, Some(_)) => {
                return Err(input(
                    "detections: this pipeline has its own detector; pass detections only to a \
                     Pipeline built with detector=None",
                ));
            }
            (_, None) => {}
        }
        // Other Python threads run meanwhile; a Python detector re-attaches for its call.
        let (pipeline, output) = (&mut state.pipeline, &mut state.output);
        let result = py.detach(|| pipeline.run_into(&ar, output));
        if let PyDetector::Callable { pending, .. } = &mut state.pipeline.detector
            && let Some(e) = pending.take()
        {
            return Err(e);
        }
        result.map_err(core)?;
        let upright = state
            .output
            .upright
            .unwrap_or_else(|| UprightView::identity(&ar));
        Ok(state
            .output
            .detections
            .iter()
            .map(|d| PyDetection::new(d, &upright))
            .collect())
    }

    /// The upright view the next `run(frame)` will detect in, without changing any state.
    fn upright(&self, frame: &PyFrame) -> PyResult<PyUprightView> {
        let state = self.lock()?;
        peek_upright(&state.pipeline, frame).map(PyUprightView)
    }

    /// The frame's image warped into that upright view: `(h', w', 3)` uint8, black outside
    /// the original image. What a detector should see.
    fn upright_image<'py>(&self, py: Python<'py>, frame: &PyFrame) -> PyResult<Bound<'py, PyAny>> {
        let state = self.lock()?;
        let view = peek_upright(&state.pipeline, frame)?;
        let ar = frame.ar_frame()?;
        let src = ar
            .image
            .ok_or_else(|| input("frame.image: this frame has no image"))?;
        let k = view.intrinsics;
        let mut rgb = vec![0u8; 3 * k.width as usize * k.height as usize];
        Warper::new()
            .warp_into_rgb8(
                &src,
                &view.upright_from_original,
                k.width,
                k.height,
                [0, 0, 0],
                &mut rgb,
            )
            .map_err(any)?;
        u8_out(py, rgb, &[k.height as usize, k.width as usize, 3])
    }

    /// The semantic map's superpoints: a dict of numpy arrays `id` (N,), `loc` (N, 3),
    /// `category_id` (N,), `score` (N,) (the best label's `E_l`), `last_seen` (N,), and the
    /// list `label` of names. Empty when the map is off.
    fn superpoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let state = self.lock()?;
        let (mut ids, mut locs, mut cats, mut scores, mut seen, mut labels) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        if let Some(map) = &state.pipeline.map {
            for s in map.snapshot() {
                ids.push(s.index as f64);
                locs.extend([s.loc.x, s.loc.y, s.loc.z]);
                cats.push(s.top_label.coco_id() as f64);
                scores.push(s.top_score);
                seen.push(s.last_seen as f64);
                labels.push(s.top_label.name());
            }
        }
        let n = ids.len();
        let d = PyDict::new(py);
        let np = py.import("numpy")?;
        let as_int = |a: Bound<'py, PyAny>| a.call_method1("astype", (np.getattr("int64")?,));
        d.set_item("id", as_int(f64_out(py, ids, &[n])?)?)?;
        d.set_item("loc", f64_out(py, locs, &[n, 3])?)?;
        d.set_item("category_id", as_int(f64_out(py, cats, &[n])?)?)?;
        d.set_item("score", f64_out(py, scores, &[n])?)?;
        d.set_item("last_seen", as_int(f64_out(py, seen, &[n])?)?)?;
        d.set_item("label", PyList::new(py, labels)?)?;
        Ok(d)
    }

    /// The object stage's objects (empty without it): one dict per object with `id`,
    /// `label`, `state` (`tentative`, `confirmed`, `lost`), `score`, `center` (world, m),
    /// `size` (`[width, height, depth]`, m), `yaw` (rad about up), `views`, `first_seen`,
    /// `last_seen`.
    fn objects<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let state = self.lock()?;
        let Some(tracker) = &state.pipeline.objects else {
            return Ok(Vec::new());
        };
        tracker
            .objects()
            .map(|o| {
                let d = PyDict::new(py);
                let b = o.bbox();
                d.set_item("id", o.id().0)?;
                d.set_item("label", o.label().0.name())?;
                d.set_item("state", o.state().name())?;
                d.set_item("score", o.score())?;
                d.set_item("center", (b.center.x, b.center.y, b.center.z))?;
                d.set_item("size", (b.size[0], b.size[1], b.size[2]))?;
                d.set_item("yaw", b.yaw)?;
                d.set_item("views", o.views())?;
                d.set_item("first_seen", o.first_seen())?;
                d.set_item("last_seen", o.last_seen())?;
                Ok(d)
            })
            .collect()
    }

    /// Saves the map (and the object stage, when on) to `path` atomically (temporary file,
    /// fsync, rename): a crash leaves the previous file or the new one, whole.
    fn save_state(&self, path: PathBuf) -> PyResult<()> {
        let state = self.lock()?;
        let map = state.pipeline.map.as_ref().ok_or_else(|| {
            input("save_state: this pipeline has no semantic map (semantic_map=False)")
        })?;
        ardet::state::save_state(&path, map, state.pipeline.objects.as_ref()).map_err(any)
    }

    /// Replaces the map (and the object stage's state) with what `save_state` wrote. The
    /// pipeline is unchanged when loading fails.
    fn load_state(&self, path: PathBuf) -> PyResult<()> {
        let mut state = self.lock()?;
        if state.pipeline.map.is_none() {
            return Err(input(
                "load_state: this pipeline has no semantic map (semantic_map=False)",
            ));
        }
        let (map, objects) = ardet::state::load_state(&path).map_err(any)?;
        match (&state.pipeline.objects, &objects) {
            (Some(_), None) => {
                return Err(input(format!(
                    "load_state: {} holds no object stage, but this pipeline has one",
                    path.display()
                )));
            }
            (None, Some(_)) => {
                return Err(input(format!(
                    "load_state: {} holds an object stage; build the pipeline with objects=True",
                    path.display()
                )));
            }
            _ => {}
        }
        state.pipeline.map = Some(map);
        state.pipeline.objects = objects;
        Ok(())
    }

    /// Number of superpoints in the map (0 when it is off).
    #[getter]
    fn n_superpoints(&self) -> PyResult<usize> {
        Ok(self.lock()?.pipeline.map.as_ref().map_or(0, |m| m.len()))
    }

    /// The paper's row name of the modules that run, e.g. `ALL` or `SF+OC+SSD`.
    #[getter]
    fn modules(&self) -> PyResult<String> {
        Ok(self.lock()?.modules.row_name())
    }

    fn __repr__(&self) -> PyResult<String> {
        let state = self.lock()?;
        let detector = match &state.pipeline.detector {
            PyDetector::Supplied(_) => "supplied",
            PyDetector::Callable { .. } => "python",
            PyDetector::Onnx(_) => "onnx",
        };
        Ok(format!(
            "Pipeline({}, detector={detector}, objects={})",
            state.modules.row_name(),
            state.pipeline.objects.is_some()
        ))
    }
}

/// The orientation stage holds the last defined roll: peek on a copy.
fn peek_upright(pipeline: &Inner, frame: &PyFrame) -> PyResult<UprightView> {
    let ar = frame.ar_frame()?;
    match &pipeline.orientation {
        Some(o) => o.clone().upright(&ar),
        None => ().upright(&ar),
    }
    .map_err(core)
}
