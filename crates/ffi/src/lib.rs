//! # ardet-ffi: ardet's C ABI
//!
//! The paper's pipeline for apps that cannot call Rust: Android through JNI, iOS through a
//! Swift bridging header, C++ directly. The header is `crates/ffi/include/ardet.h`, generated
//! by cbindgen from this crate (`tests/header.rs` fails when it is stale); `docs/mobile.md`
//! maps every ARCore and ARKit value to its argument.
//!
//! One frame, with the app's own detector:
//! 1. `ardet_pipeline_upright(p, &frame, &upright)` — the upright virtual camera (§3.1);
//!    `ardet_pipeline_upright_image` warps the frame's image (RGB, RGBA, BGRA, NV12, NV21,
//!    I420 or `YUV_420_888`, read directly) into it as RGB8 for the detector.
//! 2. The app detects in that upright image.
//! 3. `ardet_pipeline_run(p, &frame, dets, n, results, capacity, &n_results)` — scale
//!    filter, semantic map and the final score (Eq. 9), boxes back in the original image.
//!
//! With an ONNX model in the config, step 3 alone runs the detector too (`dets` null).
//!
//! Conventions: every function returns an [`ArdetStatus`]; on failure
//! [`ardet_last_error`] (thread-local) names the argument and field. No panic crosses the
//! boundary: one is caught, reported as `ARDET_STATUS_PANIC` and poisons the handle. A
//! pipeline handle is used by one thread at a time (it may move between threads); distinct
//! handles are independent. Pointers passed in are borrowed for the call only.

mod error;
mod types;

use std::ffi::c_char;
use std::path::Path;

use ardet::core::nalgebra::Point3;
use ardet::map::OnlineSemanticMap;
use ardet::paper::{Modules, PaperConfig, PaperPipeline, paper_pipeline};
use ardet::scale::ScaleDb;
use ardet_core::{
    Category, DetectContext, Detection, Detector, FrameOutput, Orientation, UprightView,
};

pub use error::{ArdetStatus, ardet_last_error};
use error::{FfiError, guard};
pub use types::{
    ArdetDepth, ArdetDetection, ArdetFrame, ArdetGeometrySource, ArdetGravityFrame, ArdetImage,
    ArdetPixelFormat, ArdetPlane, ArdetPoseKind, ArdetResult, ArdetUpright, ArdetYuvColor,
};

/// The version of this ABI; `ArdetConfig::abi_version` must equal it.
pub const ARDET_ABI_VERSION: u32 = 1;
/// `ArdetConfig::modules` bit: orientation correction (OC, §3.1).
pub const ARDET_MODULE_ORIENTATION: u32 = 1;
/// `ArdetConfig::modules` bit: scale-based filtering (SF, §3.2).
pub const ARDET_MODULE_SCALE_FILTER: u32 = 2;
/// `ArdetConfig::modules` bit: the online semantic map (OSM, §3.3).
pub const ARDET_MODULE_SEMANTIC_MAP: u32 = 4;
/// Every module: the paper's ALL row.
pub const ARDET_MODULES_ALL: u32 = 7;

/// How to build a pipeline. Fill it with `ardet_config_default`, then change fields.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetConfig {
    /// Must be `ARDET_ABI_VERSION` (set by `ardet_config_default`).
    pub abi_version: u32,
    /// `ARDET_MODULE_*` bits; `ARDET_MODULES_ALL` is the paper's full pipeline, 0 the raw
    /// detector.
    pub modules: u32,
    /// A scale database TOML file (`scale_db/*.toml` format), or null.
    pub scale_db_path: *const c_char,
    /// The same as TOML text, or null. Both null: the shipped database of all 80 COCO
    /// categories. Both set is an error.
    pub scale_db_toml: *const c_char,
    /// An ONNX detector model (YOLOX, Ultralytics or TF SSD layouts), or null for the app's own
    /// detector. ONNX Runtime 1.31 is loaded from `ORT_DYLIB_PATH` or found by discovery.
    pub onnx_model_path: *const c_char,
    /// The ONNX detector's score threshold; 0 keeps the model family's default.
    pub onnx_score_threshold: f32,
    /// Results with `p` below this are not written (0 writes all).
    pub min_p: f64,
    /// An `ArdetGeometrySource`: the sparse points (default) or the depth image.
    pub geometry_source: u32,
}

/// The detector stage of a handle: the app's detections of this frame, or an ONNX model.
enum FfiDetector {
    Supplied(Vec<Detection>),
    #[cfg(feature = "onnx")]
    Onnx(Box<ardet_detect::OnnxDetector>),
}

impl FfiDetector {
    /// The buffer of the app's detections, when the app supplies them.
    fn supplied_mut(&mut self) -> Option<&mut Vec<Detection>> {
        match self {
            FfiDetector::Supplied(dets) => Some(dets),
            #[cfg(feature = "onnx")]
            FfiDetector::Onnx(_) => None,
        }
    }
}

impl Detector for FfiDetector {
    #[cfg_attr(not(feature = "onnx"), allow(unused_variables))]
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        match self {
            FfiDetector::Supplied(dets) => {
                out.append(dets);
                Ok(())
            }
            #[cfg(feature = "onnx")]
            FfiDetector::Onnx(d) => d.detect(ctx, out),
        }
    }
}

/// An opaque pipeline: the paper's stages, the map and reused buffers. Made by
/// `ardet_pipeline_new`, freed by `ardet_pipeline_free`.
pub struct ArdetPipeline {
    pipeline: PaperPipeline<FfiDetector>,
    points: Vec<Point3<f64>>,
    output: FrameOutput,
    results: Vec<ArdetResult>,
    warper: ardet::orient::Warper,
    min_p: f64,
    poisoned: bool,
}

impl std::fmt::Debug for ArdetPipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = &self.pipeline;
        f.debug_struct("ArdetPipeline")
            .field("orientation", &p.orientation.is_some())
            .field("scale_filter", &p.scale_filter.is_some())
            .field("semantic_map", &p.map.is_some())
            .field("onnx", &self.pipeline_has_onnx())
            .field("poisoned", &self.poisoned)
            .finish_non_exhaustive()
    }
}

/// The ABI version of the loaded library (`ARDET_ABI_VERSION` of its header).
///
/// Thread safety: any thread.
#[unsafe(no_mangle)]
pub extern "C" fn ardet_abi_version() -> u32 {
    ARDET_ABI_VERSION
}

/// Fills `*out` with the defaults: the paper's full pipeline (`ARDET_MODULES_ALL`), the
/// shipped scale database, the app's own detector, every result written.
///
/// # Safety
/// `out` is null (an error) or points to writable memory for one `ArdetConfig`.
/// Thread safety: any thread.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_config_default(out: *mut ArdetConfig) -> ArdetStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let out = unsafe { out.as_mut() }.ok_or_else(|| FfiError::null("out"))?;
        *out = ArdetConfig {
            abi_version: ARDET_ABI_VERSION,
            modules: ARDET_MODULES_ALL,
            scale_db_path: std::ptr::null(),
            scale_db_toml: std::ptr::null(),
            onnx_model_path: std::ptr::null(),
            onnx_score_threshold: 0.0,
            min_p: 0.0,
            geometry_source: ArdetGeometrySource::Points as u32,
        };
        Ok(())
    })
}

fn build(config: &ArdetConfig) -> Result<ArdetPipeline, FfiError> {
    if config.abi_version != ARDET_ABI_VERSION {
        return Err(FfiError::invalid(format!(
            "config.abi_version is {}, but this library implements ABI {ARDET_ABI_VERSION}: \
             rebuild against its ardet.h",
            config.abi_version
        )));
    }
    if config.modules & !ARDET_MODULES_ALL != 0 {
        return Err(FfiError::invalid(format!(
            "config.modules {:#x} has bits other than ARDET_MODULE_* (0x7)",
            config.modules
        )));
    }
    if !config.min_p.is_finite() || !(0.0..=1.0).contains(&config.min_p) {
        return Err(FfiError::invalid(format!(
            "config.min_p {} is not in [0, 1]",
            config.min_p
        )));
    }
    // SAFETY: the caller's contract on the config's strings.
    let (db_path, db_toml, model) = unsafe {
        (
            types::optional_str(config.scale_db_path, "config.scale_db_path")?,
            types::optional_str(config.scale_db_toml, "config.scale_db_toml")?,
            types::optional_str(config.onnx_model_path, "config.onnx_model_path")?,
        )
    };
    let scale_db = match (db_path, db_toml) {
        (Some(_), Some(_)) => {
            return Err(FfiError::invalid(
                "config.scale_db_path and config.scale_db_toml are both set: pass one".into(),
            ));
        }
        (Some(path), None) => ScaleDb::from_toml_file(Path::new(path))
            .map_err(|e| FfiError::new(ArdetStatus::Io, format!("config.scale_db_path: {e}")))?,
        (None, Some(text)) => ScaleDb::from_toml_str(text, "config.scale_db_toml")
            .map_err(|e| FfiError::invalid(format!("config.scale_db_toml: {e}")))?,
        (None, None) => ScaleDb::shipped(),
    };
    let detector = match model {
        None => FfiDetector::Supplied(Vec::new()),
        Some(path) => onnx_detector(path, config.onnx_score_threshold)?,
    };
    let geometry = match config.geometry_source {
        0 => ardet::scale::GeometrySource::Points,
        1 => ardet::scale::GeometrySource::Depth,
        other => {
            return Err(FfiError::invalid(format!(
                "config.geometry_source {other} is not an ArdetGeometrySource (0-1)"
            )));
        }
    };
    let modules = Modules {
        orientation: config.modules & ARDET_MODULE_ORIENTATION != 0,
        scale_filter: config.modules & ARDET_MODULE_SCALE_FILTER != 0,
        semantic_map: config.modules & ARDET_MODULE_SEMANTIC_MAP != 0,
    };
    let pipeline = paper_pipeline(
        detector,
        PaperConfig {
            modules,
            scale_db,
            scale_filter: ardet::scale::ScaleFilterConfig {
                geometry,
                ..ardet::scale::ScaleFilterConfig::default()
            },
            ..PaperConfig::default()
        },
    )
    .map_err(|e| FfiError::invalid(format!("config: {e}")))?;
    Ok(ArdetPipeline {
        pipeline,
        points: Vec::new(),
        output: FrameOutput::default(),
        results: Vec::new(),
        warper: ardet::orient::Warper::new(),
        min_p: config.min_p,
        poisoned: false,
    })
}

#[cfg(feature = "onnx")]
fn onnx_detector(path: &str, threshold: f32) -> Result<FfiDetector, FfiError> {
    let fail = |e: ardet_detect::Error| {
        FfiError::new(
            ArdetStatus::Io,
            format!("config.onnx_model_path {path}: {e}"),
        )
    };
    let mut builder = ardet_detect::OnnxDetector::builder();
    if threshold != 0.0 {
        builder = builder
            .with_score_threshold(threshold)
            .map_err(|e| FfiError::invalid(format!("config.onnx_score_threshold: {e}")))?;
    }
    let detector = builder.commit_from_file(path).map_err(fail)?;
    Ok(FfiDetector::Onnx(Box::new(detector)))
}

#[cfg(not(feature = "onnx"))]
fn onnx_detector(path: &str, _threshold: f32) -> Result<FfiDetector, FfiError> {
    Err(FfiError::new(
        ArdetStatus::Unsupported,
        format!("config.onnx_model_path {path}: this library was built without the onnx feature"),
    ))
}

/// Makes a pipeline from `*config` and stores it in `*out`.
///
/// # Safety
/// `config` points to an `ArdetConfig` whose strings are null or NUL-terminated; `out`
/// points to writable memory for one pointer. On failure `*out` is set to null.
/// Ownership: the caller owns the new handle and frees it with `ardet_pipeline_free`; the
/// config and its strings are only read during the call. Thread safety: any thread.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_new(
    config: *const ArdetConfig,
    out: *mut *mut ArdetPipeline,
) -> ArdetStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let out = unsafe { out.as_mut() }.ok_or_else(|| FfiError::null("out"))?;
        *out = std::ptr::null_mut();
        // SAFETY: the caller's contract.
        let config = unsafe { config.as_ref() }.ok_or_else(|| FfiError::null("config"))?;
        *out = Box::into_raw(Box::new(build(config)?));
        Ok(())
    })
}

/// Frees a pipeline made by `ardet_pipeline_new`; null is ignored.
///
/// # Safety
/// `pipeline` is null or a handle from `ardet_pipeline_new` not yet freed, and no other
/// thread is using it. Ownership: the handle is invalid afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_free(pipeline: *mut ArdetPipeline) {
    if pipeline.is_null() {
        return;
    }
    // A panicking destructor must not unwind into C either.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: the caller's contract: a live handle from Box::into_raw.
        drop(unsafe { Box::from_raw(pipeline) });
    }));
}

/// Runs `body` on a live, unpoisoned handle; a panic poisons it.
fn with_pipeline(
    pipeline: *mut ArdetPipeline,
    body: impl FnOnce(&mut ArdetPipeline) -> Result<(), FfiError>,
) -> ArdetStatus {
    // SAFETY (of the dereferences below): the exported functions' contract, a live handle
    // used by this thread alone.
    if let Some(p) = unsafe { pipeline.as_ref() }
        && p.poisoned
    {
        return guard(|| {
            Err(FfiError::new(
                ArdetStatus::Poisoned,
                "pipeline was poisoned by an earlier internal error: free it and make a new one"
                    .into(),
            ))
        });
    }
    let status = guard(|| {
        let p = unsafe { pipeline.as_mut() }.ok_or_else(|| FfiError::null("pipeline"))?;
        body(p)
    });
    if status == ArdetStatus::Panic
        && let Some(p) = unsafe { pipeline.as_mut() }
    {
        p.poisoned = true;
    }
    status
}

impl ArdetPipeline {
    fn pipeline_has_onnx(&self) -> bool {
        #[cfg(feature = "onnx")]
        return matches!(self.pipeline.detector, FfiDetector::Onnx(_));
        #[cfg(not(feature = "onnx"))]
        false
    }

    /// The upright view the next `run` of `frame` will use, without changing any state.
    ///
    /// # Safety
    /// `frame`'s pointers satisfy [`ArdetFrame`]'s contract.
    unsafe fn peek_upright(&mut self, frame: &ArdetFrame) -> Result<UprightView, FfiError> {
        // SAFETY: forwarded.
        unsafe { types::points(frame, &mut self.points)? };
        let ar = unsafe { types::ar_frame(frame, &self.points)? };
        // The orientation stage holds the last defined roll: peek on a copy.
        let upright = match &self.pipeline.orientation {
            Some(o) => o.clone().upright(&ar),
            None => ().upright(&ar),
        };
        upright.map_err(|e| FfiError::new(ArdetStatus::Pipeline, format!("orientation: {e}")))
    }
}

fn upright_out(v: &UprightView) -> ArdetUpright {
    let m = v.upright_from_original.matrix();
    let k = &v.intrinsics;
    ArdetUpright {
        roll_rad: v.roll_rad,
        width: k.width,
        height: k.height,
        upright_from_original: [
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 0)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 0)],
            m[(2, 1)],
            m[(2, 2)],
        ],
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
    }
}

/// The upright virtual camera `ardet_pipeline_run` will detect this frame in (paper §3.1):
/// run the app's detector on the frame seen through it and pass its boxes in its pixels.
/// Changes no state: the same frame gives the same view in the following `run`.
///
/// # Safety
/// `pipeline` is a live handle used by this thread alone; `frame` points to an
/// `ArdetFrame` whose pointers satisfy its contract; `out` points to a writable
/// `ArdetUpright`. Nothing is retained after the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_upright(
    pipeline: *mut ArdetPipeline,
    frame: *const ArdetFrame,
    out: *mut ArdetUpright,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let frame = unsafe { frame.as_ref() }.ok_or_else(|| FfiError::null("frame"))?;
        let out = unsafe { out.as_mut() }.ok_or_else(|| FfiError::null("out"))?;
        *out = upright_out(&unsafe { p.peek_upright(frame)? });
        Ok(())
    })
}

/// Warps the frame's image into its upright view as tightly packed RGB8
/// (`upright.width · upright.height · 3` bytes), in one pass straight from the camera's
/// layout (no intermediate RGB image). `*upright` receives the view; when `rgb_len` is too
/// small nothing is written to `rgb` and the status is `ARDET_STATUS_BUFFER_TOO_SMALL`
/// (`*upright` then tells the size). Changes no state.
///
/// # Safety
/// As `ardet_pipeline_upright`, with `frame->image` set; `rgb` is writable for `rgb_len`
/// bytes (or null with `rgb_len` 0, to ask for the size).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_upright_image(
    pipeline: *mut ArdetPipeline,
    frame: *const ArdetFrame,
    rgb: *mut u8,
    rgb_len: usize,
    upright: *mut ArdetUpright,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let frame = unsafe { frame.as_ref() }.ok_or_else(|| FfiError::null("frame"))?;
        let upright = unsafe { upright.as_mut() }.ok_or_else(|| FfiError::null("upright"))?;
        let view = unsafe { p.peek_upright(frame)? };
        *upright = upright_out(&view);
        // SAFETY: the caller's contract.
        let image = unsafe { frame.image.as_ref() }.ok_or_else(|| FfiError::null("frame.image"))?;
        let image = unsafe { types::image_view(image)? };
        let (w, h) = (view.intrinsics.width, view.intrinsics.height);
        let needed = 3 * w as usize * h as usize;
        if rgb_len < needed {
            return Err(FfiError::new(
                ArdetStatus::BufferTooSmall,
                format!(
                    "rgb_len {rgb_len} is less than the {needed} bytes of a {w}x{h} RGB8 image"
                ),
            ));
        }
        if rgb.is_null() {
            return Err(FfiError::null("rgb"));
        }
        // SAFETY: non-null and writable for rgb_len ≥ needed bytes by the caller's contract.
        let out = unsafe { std::slice::from_raw_parts_mut(rgb, needed) };
        p.warper
            .warp_into_rgb8(&image, &view.upright_from_original, w, h, [0, 0, 0], out)
            .map_err(|e| FfiError::invalid(format!("frame.image: {e}")))
    })
}

/// Runs the pipeline on one frame and writes its detections into `results`.
///
/// `dets` are the app's detections of this frame in the upright view's pixels
/// (`ardet_pipeline_upright`), `n_dets` of them; with an ONNX model in the config pass null
/// and 0. The frame is processed (the map updated) whether or not `results` is large enough:
/// `*n_results` receives the number of results; when it exceeds `capacity` the status is
/// `ARDET_STATUS_BUFFER_TOO_SMALL`, nothing is written, and `ardet_pipeline_results` fetches
/// them into a larger buffer.
///
/// # Safety
/// `pipeline` is a live handle used by this thread alone; `frame` satisfies
/// [`ArdetFrame`]'s contract; `dets` is readable for `n_dets` elements (null when 0);
/// `results` is writable for `capacity` elements (null when 0); `n_results` is writable.
/// Nothing is retained after the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_run(
    pipeline: *mut ArdetPipeline,
    frame: *const ArdetFrame,
    dets: *const ArdetDetection,
    n_dets: usize,
    results: *mut ArdetResult,
    capacity: usize,
    n_results: *mut usize,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let frame = unsafe { frame.as_ref() }.ok_or_else(|| FfiError::null("frame"))?;
        let n_out = unsafe { n_results.as_mut() }.ok_or_else(|| FfiError::null("n_results"))?;
        *n_out = 0;
        if n_dets > ardet_core::limits::MAX_DETECTIONS_PER_FRAME {
            return Err(FfiError::invalid(format!(
                "n_dets {n_dets} exceeds the limit of {}",
                ardet_core::limits::MAX_DETECTIONS_PER_FRAME
            )));
        }
        let supplied: &[ArdetDetection] = if n_dets == 0 {
            &[]
        } else if dets.is_null() {
            return Err(FfiError::null("dets"));
        } else {
            // SAFETY: non-null, readable for n_dets (bounded above) elements.
            unsafe { std::slice::from_raw_parts(dets, n_dets) }
        };
        match &mut p.pipeline.detector {
            FfiDetector::Supplied(buffer) => {
                buffer.clear();
                for (i, d) in supplied.iter().enumerate() {
                    buffer.push(detection(d, i)?);
                }
            }
            #[cfg(feature = "onnx")]
            FfiDetector::Onnx(_) => {
                if n_dets != 0 {
                    return Err(FfiError::invalid(format!(
                        "dets: {n_dets} detections given to a pipeline with an ONNX detector \
                         (pass null and 0)"
                    )));
                }
            }
        }
        // SAFETY: forwarded.
        unsafe { types::points(frame, &mut p.points)? };
        let ar = unsafe { types::ar_frame(frame, &p.points)? };
        let run = p.pipeline.run_into(&ar, &mut p.output);
        if let Some(buffer) = p.pipeline.detector.supplied_mut() {
            buffer.clear();
        }
        run.map_err(|e| FfiError::new(ArdetStatus::Pipeline, format!("pipeline: {e}")))?;
        let upright = p
            .output
            .upright
            .ok_or_else(|| FfiError::new(ArdetStatus::Pipeline, "no upright view".into()))?;
        p.results.clear();
        let min_p = p.min_p;
        p.results.extend(
            p.output
                .detections
                .iter()
                .filter(|d| d.p >= min_p)
                .map(|d| result(d, &upright)),
        );
        // SAFETY: forwarded.
        unsafe { copy_results(&p.results, results, capacity, n_out) }
    })
}

/// Copies the results of the last `ardet_pipeline_run` again (for a caller whose buffer
/// was too small). Same contract for `results`, `capacity` and `n_results` as the run.
///
/// # Safety
/// As `ardet_pipeline_run`'s `results`, `capacity` and `n_results`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_results(
    pipeline: *mut ArdetPipeline,
    results: *mut ArdetResult,
    capacity: usize,
    n_results: *mut usize,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let n_out = unsafe { n_results.as_mut() }.ok_or_else(|| FfiError::null("n_results"))?;
        unsafe { copy_results(&p.results, results, capacity, n_out) }
    })
}

/// # Safety
/// `out` is writable for `capacity` elements (or null when 0).
unsafe fn copy_results(
    results: &[ArdetResult],
    out: *mut ArdetResult,
    capacity: usize,
    n_out: &mut usize,
) -> Result<(), FfiError> {
    *n_out = results.len();
    if results.len() > capacity {
        return Err(FfiError::new(
            ArdetStatus::BufferTooSmall,
            format!(
                "results: capacity {capacity} is less than the {} results of the frame \
                 (fetch them with ardet_pipeline_results)",
                results.len()
            ),
        ));
    }
    if results.is_empty() {
        return Ok(());
    }
    if out.is_null() {
        return Err(FfiError::null("results"));
    }
    // SAFETY: non-null, writable for capacity ≥ results.len() elements, and not overlapping
    // the handle's own buffer (the caller's memory).
    unsafe { std::ptr::copy_nonoverlapping(results.as_ptr(), out, results.len()) };
    Ok(())
}

fn detection(d: &ArdetDetection, i: usize) -> Result<Detection, FfiError> {
    let field = |name: &str| format!("dets[{i}].{name}");
    let label = Category::from_coco_id(d.label).ok_or_else(|| {
        FfiError::invalid(format!(
            "{} {} is not a COCO category id",
            field("label"),
            d.label
        ))
    })?;
    if !(0.0..=1.0).contains(&d.score) {
        return Err(FfiError::invalid(format!(
            "{} {} is not in [0, 1]",
            field("score"),
            d.score
        )));
    }
    let bbox = ardet_core::BBox::new(d.x0 as f64, d.y0 as f64, d.x1 as f64, d.y1 as f64)
        .map_err(|e| FfiError::invalid(format!("{}: {e}", field("x0..y1"))))?;
    Ok(Detection {
        bbox,
        label,
        p_l: d.score as f64,
    })
}

fn result(d: &ardet_core::FusedDetection, upright: &UprightView) -> ArdetResult {
    let b = d.bbox_in_original(upright);
    let mut r = ArdetResult {
        x0: b.x0,
        y0: b.y0,
        x1: b.x1,
        y1: b.y1,
        label: d.label.coco_id(),
        p: d.p,
        p_l: d.p_l,
        p_scale: d.p_scale,
        p_map: d.p_map,
        ..ArdetResult::default()
    };
    if let Some(g) = &d.geometry {
        r.has_geometry = 1;
        r.loc = [g.loc.x, g.loc.y, g.loc.z];
        r.distance_m = g.distance_m;
        r.size_m = g.size_m;
        r.n_points = g.n_points as u64;
    }
    r
}

/// Saves the semantic map to `path` atomically (temporary file, fsync, rename: a crash
/// leaves the previous file whole).
///
/// # Safety
/// `pipeline` is a live handle used by this thread alone; `path` is a NUL-terminated UTF-8
/// string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_save_map(
    pipeline: *mut ArdetPipeline,
    path: *const c_char,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let path = unsafe { map_path(path)? };
        let map = p.pipeline.map.as_ref().ok_or_else(no_map)?;
        map.save_to_path(path).map_err(map_io)
    })
}

/// Replaces the semantic map by the one saved at `path` (the file's own configuration).
/// On error the current map is kept.
///
/// # Safety
/// As `ardet_pipeline_save_map`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ardet_pipeline_load_map(
    pipeline: *mut ArdetPipeline,
    path: *const c_char,
) -> ArdetStatus {
    with_pipeline(pipeline, |p| {
        // SAFETY: the caller's contract.
        let path = unsafe { map_path(path)? };
        let slot = p.pipeline.map.as_mut().ok_or_else(no_map)?;
        *slot = OnlineSemanticMap::load_from_path(path).map_err(map_io)?;
        Ok(())
    })
}

/// The map file argument of save and load.
///
/// # Safety
/// `path` is null (an error) or a NUL-terminated string.
unsafe fn map_path<'a>(path: *const c_char) -> Result<&'a str, FfiError> {
    // SAFETY: forwarded.
    unsafe { types::optional_str(path, "path")? }.ok_or_else(|| FfiError::null("path"))
}

fn map_io(e: ardet::map::MapError) -> FfiError {
    FfiError::new(ArdetStatus::Io, format!("path: {e}"))
}

fn no_map() -> FfiError {
    FfiError::new(
        ArdetStatus::Unsupported,
        "the pipeline has no semantic map (ARDET_MODULE_SEMANTIC_MAP is off)".into(),
    )
}
