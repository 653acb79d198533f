//! The ONNX Runtime backend (feature `onnx`): [`OnnxDetector`] and its builder.

use std::path::{Path, PathBuf};

use ardet_core::{BBox, DetectContext, Detection, Detector, ImageView, UprightView};
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::{TensorElementType, TensorRef, ValueType};

use crate::binding::DecoderBinding;
use crate::decode::{Candidate, TensorView};
use crate::error::{Error, Result};
use crate::family::OutputLayout;
use crate::input::{ElementType, InputSpec};
use crate::nms::{Postprocess, suppress};
use crate::resize::Resizer;
use crate::runtime;

/// The input size used when the model declares dynamic spatial dimensions and none is given
/// ([`OnnxDetectorBuilder::with_input_size`]): 300x300, the paper's SSD MobileNet v1 input.
pub const DEFAULT_DYNAMIC_INPUT_SIZE: (u32, u32) = (300, 300);

/// ONNX Runtime graph optimisation level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OptimizationLevel {
    /// No graph optimisation.
    Disable,
    /// Constant folding and redundant-node elimination.
    Basic,
    /// Plus complex node fusions.
    Extended,
    /// Everything, including layout optimisations (ONNX Runtime's default).
    #[default]
    All,
}

impl OptimizationLevel {
    fn to_ort(self) -> GraphOptimizationLevel {
        match self {
            OptimizationLevel::Disable => GraphOptimizationLevel::Disable,
            OptimizationLevel::Basic => GraphOptimizationLevel::Level1,
            OptimizationLevel::Extended => GraphOptimizationLevel::Level2,
            OptimizationLevel::All => GraphOptimizationLevel::All,
        }
    }
}

/// Builds an [`OnnxDetector`]: session options, then overrides of what is otherwise chosen
/// from the model, then [`OnnxDetectorBuilder::commit_from_file`].
///
/// Everything not overridden is chosen from the model: the decoder from its output names and
/// the shapes of the tensors a probe inference actually returns ([`DecoderBinding::select`]),
/// the preprocessing from the decoder's model family ([`InputSpec::for_layout`]) and the
/// declared input, the post-processing from the family ([`Postprocess::for_layout`]).
#[derive(Debug, Clone)]
pub struct OnnxDetectorBuilder {
    dylib_path: Option<PathBuf>,
    intra_threads: usize,
    optimization: OptimizationLevel,
    layout: Option<OutputLayout>,
    input: Option<InputSpec>,
    input_size: Option<(u32, u32)>,
    postprocess: Option<Postprocess>,
    score_threshold: Option<f32>,
    top_k: Option<usize>,
}

impl Default for OnnxDetectorBuilder {
    fn default() -> Self {
        OnnxDetectorBuilder {
            dylib_path: None,
            intra_threads: 1,
            optimization: OptimizationLevel::All,
            layout: None,
            input: None,
            input_size: None,
            postprocess: None,
            score_threshold: None,
            top_k: None,
        }
    }
}

impl OnnxDetectorBuilder {
    /// One intra-op thread, all graph optimisations, everything else from the model.
    pub fn new() -> Self {
        Self::default()
    }

    /// Loads ONNX Runtime from this file instead of `ORT_DYLIB_PATH` or discovery
    /// ([`crate::find_runtime`]).
    pub fn with_dylib_path(mut self, path: impl Into<PathBuf>) -> Self {
        self.dylib_path = Some(path.into());
        self
    }

    /// Threads ONNX Runtime uses inside one operator (1 ..= [`ardet_core::limits::MAX_THREADS`]).
    pub fn with_intra_threads(mut self, threads: usize) -> Result<Self> {
        if ardet_core::limits::check_threads("intra_threads", threads).is_err() {
            return Err(Error::InvalidConfig {
                field: "intra_threads".into(),
                reason: format!(
                    "{threads}: must lie in 1..={} (ardet_core::limits::MAX_THREADS)",
                    ardet_core::limits::MAX_THREADS
                ),
            });
        }
        self.intra_threads = threads;
        Ok(self)
    }

    /// The graph optimisation level.
    pub fn with_optimization_level(mut self, level: OptimizationLevel) -> Result<Self> {
        self.optimization = level;
        Ok(self)
    }

    /// Decodes the outputs with this layout instead of choosing one.
    pub fn with_layout(mut self, layout: OutputLayout) -> Result<Self> {
        self.layout = Some(layout);
        Ok(self)
    }

    /// Writes the input tensor with this spec instead of the family's usual one.
    pub fn with_input(mut self, spec: InputSpec) -> Result<Self> {
        spec.validate()?;
        self.input = Some(spec);
        Ok(self)
    }

    /// The tensor size for a model whose input has dynamic spatial dimensions.
    pub fn with_input_size(mut self, width: u32, height: u32) -> Result<Self> {
        if !(1..=1 << 14).contains(&width) || !(1..=1 << 14).contains(&height) {
            return Err(Error::InvalidConfig {
                field: "input_size".into(),
                reason: format!("{width}x{height} is not in 1..=16384"),
            });
        }
        self.input_size = Some((width, height));
        Ok(self)
    }

    /// Replaces the family's score threshold, NMS and top-K altogether.
    pub fn with_postprocess(mut self, postprocess: Postprocess) -> Result<Self> {
        postprocess.validate()?;
        self.postprocess = Some(postprocess);
        Ok(self)
    }

    /// Keeps candidates with score `>` this (in `[0, 1]`).
    pub fn with_score_threshold(mut self, threshold: f32) -> Result<Self> {
        if !(0.0..=1.0).contains(&threshold) {
            return Err(Error::InvalidConfig {
                field: "score_threshold".into(),
                reason: format!("must lie in [0, 1], got {threshold}"),
            });
        }
        self.score_threshold = Some(threshold);
        Ok(self)
    }

    /// Keeps at most `k` detections per frame (the paper: 10).
    pub fn with_top_k(mut self, k: usize) -> Result<Self> {
        self.top_k = Some(k);
        Ok(self)
    }

    /// Loads ONNX Runtime (once per process), the model, runs one probe inference to learn
    /// the actual output shapes, and chooses the decoder and preprocessing.
    ///
    /// Errors: [`Error::RuntimeNotFound`] / [`Error::RuntimeLoad`] for the library,
    /// [`Error::ModelLoad`] for a missing, truncated or invalid file, [`Error::UnsupportedInput`]
    /// and [`Error::UnsupportedOutputs`] for a model ardet cannot feed or decode.
    pub fn commit_from_file(self, model_path: impl AsRef<Path>) -> Result<OnnxDetector> {
        let path = model_path.as_ref();
        let env = runtime::environment(self.dylib_path.as_deref())?;
        let model_error = |reason: String| Error::ModelLoad {
            path: path.to_path_buf(),
            reason,
        };
        if !path.is_file() {
            return Err(model_error("no such file".into()));
        }
        let session = Session::builder(env)
            .map_err(|e| model_error(e.to_string()))?
            .with_optimization_level(self.optimization.to_ort())
            .map_err(|e| model_error(e.to_string()))?
            .with_intra_threads(self.intra_threads)
            .map_err(|e| model_error(e.to_string()))?
            .with_inter_threads(1)
            .map_err(|e| model_error(e.to_string()))?
            .commit_from_file(path)
            .map_err(|e| model_error(e.to_string()))?;
        OnnxDetector::from_session(session, path, &self)
    }
}

/// What the model's single input declares.
struct DeclaredInput {
    layout: ardet_orient::Layout,
    element: ElementType,
    size: Option<(u32, u32)>,
}

fn declared_input(session: &Session) -> Result<DeclaredInput> {
    let unsupported = |reason: String| Error::UnsupportedInput { reason };
    let [input] = session.inputs() else {
        return Err(unsupported(format!(
            "ardet feeds one image tensor, the model has {} inputs ({})",
            session.inputs().len(),
            session
                .inputs()
                .iter()
                .map(|i| i.name())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    };
    let ValueType::Tensor { ty, shape, .. } = input.dtype() else {
        return Err(unsupported(format!(
            "input {} is not a tensor",
            input.name()
        )));
    };
    let element = match ty {
        TensorElementType::Float32 => ElementType::F32,
        TensorElementType::Uint8 => ElementType::U8,
        other => {
            return Err(unsupported(format!(
                "input {} is {other:?}; ardet writes float32 or uint8",
                input.name()
            )));
        }
    };
    let dims: &[i64] = shape;
    let bad_shape = || {
        unsupported(format!(
            "input {} declares shape {dims:?}; ardet writes [1, 3, H, W] or [1, H, W, 3]",
            input.name()
        ))
    };
    let [n, a, b, c] = *dims else {
        return Err(bad_shape());
    };
    // Batch 1, or dynamic (-1): ardet feeds one frame.
    if n == 0 || n > 1 {
        return Err(bad_shape());
    }
    let (layout, h, w) = if a == 3 {
        (ardet_orient::Layout::Nchw, b, c)
    } else if c == 3 {
        (ardet_orient::Layout::Nhwc, a, b)
    } else {
        return Err(bad_shape());
    };
    let size = match (w, h) {
        (w, h) if w > 0 && h > 0 => Some((
            u32::try_from(w).map_err(|_| bad_shape())?,
            u32::try_from(h).map_err(|_| bad_shape())?,
        )),
        (w, h) if w <= 0 && h <= 0 => None,
        _ => return Err(bad_shape()),
    };
    // Checked before the probe allocates the tensor (issue 16: [1, 3, 100000, 100000] asked
    // for 120 GB first).
    if let Some((w, h)) = size {
        ardet_core::limits::check_image_size("input", u64::from(w), u64::from(h))
            .and_then(|()| {
                ardet_core::limits::tensor_elements("input", &[3, w as usize, h as usize])
            })
            .map_err(|e| Error::UnsupportedInput {
                reason: format!("{}: {e}", input.name()),
            })?;
    }
    Ok(DeclaredInput {
        layout,
        element,
        size,
    })
}

/// A [`Detector`] over an ONNX model: warps the original image through
/// `tensor_from_upright · upright_from_original` straight into the input tensor (rotation,
/// letterbox, channel order and normalisation in one bilinear pass, `ardet-orient`'s
/// [`ardet_orient::Warper`]; when the upright frame is the original, an OpenCV-compatible
/// separable resize instead, see the crate docs), runs the model, decodes,
/// suppresses, maps the boxes back into the upright frame's pixels and clamps them to the
/// upright canvas. The input tensor and the decoder's buffers live in the struct; per frame
/// only ONNX Runtime's own output tensors and a small vector of views onto them are allocated.
///
/// Build one with [`OnnxDetector::builder`] or [`OnnxDetector::from_file`].
pub struct OnnxDetector {
    session: Session,
    model_path: PathBuf,
    binding: DecoderBinding,
    input: InputSpec,
    postprocess: Postprocess,
    warper: ardet_orient::Warper,
    resizer: Resizer,
    tensor: Vec<f32>,
    tensor_u8: Vec<u8>,
    output_shapes: Vec<Vec<usize>>,
    candidates: Vec<Candidate>,
    kept: Vec<Candidate>,
}

impl std::fmt::Debug for OnnxDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxDetector")
            .field("model_path", &self.model_path)
            .field("binding", &self.binding)
            .field("input", &self.input)
            .field("postprocess", &self.postprocess)
            .finish_non_exhaustive()
    }
}

impl OnnxDetector {
    /// A builder with the defaults of [`OnnxDetectorBuilder::new`].
    pub fn builder() -> OnnxDetectorBuilder {
        OnnxDetectorBuilder::new()
    }

    /// A detector with every default (one thread, layout, preprocessing and post-processing
    /// chosen from the model).
    pub fn from_file(model_path: impl AsRef<Path>) -> Result<Self> {
        OnnxDetectorBuilder::new().commit_from_file(model_path)
    }

    fn from_session(
        mut session: Session,
        path: &Path,
        options: &OnnxDetectorBuilder,
    ) -> Result<Self> {
        let declared = declared_input(&session)?;
        let size = match (declared.size, options.input_size, options.input) {
            (Some(fixed), Some(asked), _) if fixed != asked => {
                return Err(Error::UnsupportedInput {
                    reason: format!(
                        "the model's input is fixed at {}x{}, {}x{} was asked",
                        fixed.0, fixed.1, asked.0, asked.1
                    ),
                });
            }
            (Some(fixed), _, Some(spec)) if fixed != spec.size() => {
                return Err(Error::UnsupportedInput {
                    reason: format!(
                        "the model's input is fixed at {}x{}, the input spec is {}x{}",
                        fixed.0,
                        fixed.1,
                        spec.size().0,
                        spec.size().1
                    ),
                });
            }
            (Some(fixed), _, _) => fixed,
            (None, Some(asked), _) => asked,
            (None, None, Some(spec)) => spec.size(),
            (None, None, None) => DEFAULT_DYNAMIC_INPUT_SIZE,
        };
        // Probe: one inference on a blank tensor gives the actual output shapes.
        let probe_spec = InputSpec {
            tensor: ardet_orient::TensorSpec {
                layout: declared.layout,
                ..ardet_orient::TensorSpec::raw(size.0, size.1)
            },
            resize: crate::input::Resize::Stretch,
            element: declared.element,
        };
        let mut tensor = vec![0.0f32; probe_spec.len()];
        let mut tensor_u8 = match declared.element {
            ElementType::U8 => vec![0u8; probe_spec.len()],
            ElementType::F32 => Vec::new(),
        };
        let mut output_shapes = Vec::new();
        let binding = {
            let outputs = run(
                &mut session,
                &probe_spec,
                &tensor,
                &tensor_u8,
                &mut output_shapes,
            )?;
            let views = views(&outputs, &output_shapes)?;
            match options.layout {
                Some(layout) => DecoderBinding::bind(layout, &views, size)?,
                None => DecoderBinding::select(&views, size)?,
            }
        };
        let input = match options.input {
            Some(spec) => spec,
            None => InputSpec::for_layout(
                &binding.layout,
                size.0,
                size.1,
                declared.layout,
                declared.element,
            ),
        };
        if input.tensor.layout != declared.layout || input.element != declared.element {
            return Err(Error::UnsupportedInput {
                reason: format!(
                    "the input spec writes {:?} {:?}, the model declares {:?} {:?}",
                    input.tensor.layout, input.element, declared.layout, declared.element
                ),
            });
        }
        input.validate()?;
        let mut postprocess = options
            .postprocess
            .unwrap_or_else(|| Postprocess::for_layout(&binding.layout));
        if let Some(t) = options.score_threshold {
            postprocess.score_threshold = t;
        }
        if let Some(k) = options.top_k {
            postprocess.top_k = k;
        }
        postprocess.validate()?;
        tensor.resize(input.len(), 0.0);
        tensor_u8.resize(
            if input.element == ElementType::U8 {
                input.len()
            } else {
                0
            },
            0,
        );
        Ok(OnnxDetector {
            session,
            model_path: path.to_path_buf(),
            binding,
            input,
            postprocess,
            warper: ardet_orient::Warper::default(),
            resizer: Resizer::default(),
            tensor,
            tensor_u8,
            output_shapes,
            candidates: Vec::new(),
            kept: Vec::new(),
        })
    }

    /// The decoder in use.
    pub fn layout(&self) -> OutputLayout {
        self.binding.layout
    }

    /// The preprocessing in use.
    pub fn input_spec(&self) -> &InputSpec {
        &self.input
    }

    /// The post-processing in use.
    pub fn postprocess(&self) -> &Postprocess {
        &self.postprocess
    }

    /// Changes the post-processing (e.g. a lower threshold for an evaluation).
    pub fn set_postprocess(&mut self, postprocess: Postprocess) -> Result<()> {
        postprocess.validate()?;
        self.postprocess = postprocess;
        Ok(())
    }

    /// The model file.
    pub fn model_path(&self) -> &Path {
        &self.model_path
    }

    /// Detects in `image` as seen through `upright` (boxes in the upright canvas' pixels),
    /// appending to `out`. [`Detector::detect`] calls this with the frame's image and view.
    pub fn detect_in_view(
        &mut self,
        image: &ImageView<'_>,
        upright: &UprightView,
        out: &mut Vec<Detection>,
    ) -> Result<()> {
        let (canvas_w, canvas_h) = (upright.intrinsics.width, upright.intrinsics.height);
        let letterbox = self.input.letterbox(canvas_w, canvas_h)?;
        let upright_from_tensor =
            letterbox
                .src_from_tensor()
                .ok_or_else(|| Error::InvalidView {
                    reason: format!("degenerate letterbox of a {canvas_w}x{canvas_h} canvas"),
                })?;
        if is_identity(&upright.upright_from_original)
            && (image.width(), image.height()) == (canvas_w, canvas_h)
        {
            // No rotation: the reference-compatible separable resize (see `resize`).
            self.resizer.resize_into_tensor(
                image,
                letterbox.content,
                &self.input.tensor,
                &mut self.tensor,
            )?;
        } else {
            let tensor_from_original = letterbox.tensor_from_original(upright);
            self.warper
                .warp_into_tensor(
                    image,
                    &tensor_from_original,
                    letterbox.content,
                    &self.input.tensor,
                    &mut self.tensor,
                )
                .map_err(|source| Error::Preprocess { source })?;
        }
        if self.input.element == ElementType::U8 {
            for (dst, src) in self.tensor_u8.iter_mut().zip(&self.tensor) {
                *dst = src.round().clamp(0.0, 255.0) as u8;
            }
        }
        self.candidates.clear();
        {
            let outputs = run(
                &mut self.session,
                &self.input,
                &self.tensor,
                &self.tensor_u8,
                &mut self.output_shapes,
            )?;
            let views = views(&outputs, &self.output_shapes)?;
            self.binding.decode(
                &views,
                self.input.size(),
                self.postprocess.score_threshold,
                &mut self.candidates,
            )?;
        }
        self.kept.clear();
        suppress(
            &mut self.candidates,
            self.postprocess.nms.as_ref(),
            self.postprocess.top_k,
            &mut self.kept,
        );
        for c in &self.kept {
            let in_tensor = BBox {
                x0: c.x0 as f64,
                y0: c.y0 as f64,
                x1: c.x1 as f64,
                y1: c.y1 as f64,
            };
            let bbox = in_tensor
                .mapped(&upright_from_tensor)
                .clamp(canvas_w as f64, canvas_h as f64);
            if bbox.area() > 0.0 {
                out.push(Detection {
                    bbox,
                    label: c.label,
                    p_l: (c.score as f64).clamp(0.0, 1.0),
                });
            }
        }
        Ok(())
    }

    /// Detects in `image` as it is (no rotation): boxes in the image's pixels.
    pub fn detect_image(&mut self, image: &ImageView<'_>, out: &mut Vec<Detection>) -> Result<()> {
        let view = identity_view(image)?;
        self.detect_in_view(image, &view, out)
    }
}

/// Whether `a` is the identity (to rounding): the upright frame is the original.
fn is_identity(a: &nalgebra::Affine2<f64>) -> bool {
    (a.matrix() - nalgebra::Matrix3::identity())
        .iter()
        .all(|v| v.abs() < 1e-9)
}

/// The identity upright view of an image with no camera: a nominal `K` whose canvas is the
/// image.
fn identity_view(image: &ImageView<'_>) -> Result<UprightView> {
    let (w, h) = (image.width(), image.height());
    let k = ardet_core::Intrinsics::new(
        w.max(h) as f64,
        w.max(h) as f64,
        w as f64 / 2.0,
        h as f64 / 2.0,
        w,
        h,
    )
    .map_err(|e| Error::InvalidView {
        reason: e.to_string(),
    })?;
    let frame = ardet_core::ArFrame::new(
        k,
        nalgebra::Isometry3::identity(),
        ardet_core::Gravity::arcore_world(),
    );
    Ok(UprightView::identity(&frame))
}

fn run<'s>(
    session: &'s mut Session,
    spec: &InputSpec,
    tensor: &[f32],
    tensor_u8: &[u8],
    shapes: &mut Vec<Vec<usize>>,
) -> Result<ort::session::SessionOutputs<'s>> {
    let inference = |e: ort::Error| Error::Inference {
        reason: e.to_string(),
    };
    let shape = spec.shape();
    let outputs = match spec.element {
        ElementType::F32 => {
            let value = TensorRef::from_array_view((shape, tensor)).map_err(inference)?;
            session.run(ort::inputs![value]).map_err(inference)?
        }
        ElementType::U8 => {
            let value = TensorRef::from_array_view((shape, tensor_u8)).map_err(inference)?;
            session.run(ort::inputs![value]).map_err(inference)?
        }
    };
    shapes.resize_with(outputs.len(), Vec::new);
    for ((_, value), dims) in outputs.iter().zip(shapes.iter_mut()) {
        dims.clear();
        if let ValueType::Tensor { shape, .. } = value.dtype() {
            dims.extend(shape.iter().map(|&d| d.max(0) as usize));
        }
    }
    Ok(outputs)
}

/// The float32 outputs as decoder views (outputs of other types are left out: no decoder
/// reads them).
fn views<'a>(
    outputs: &'a ort::session::SessionOutputs<'_>,
    shapes: &'a [Vec<usize>],
) -> Result<Vec<TensorView<'a>>> {
    let mut views = Vec::with_capacity(outputs.len());
    for ((i, name), shape) in outputs.keys().enumerate().zip(shapes) {
        // `keys` and the values are aligned, and `i < outputs.len()`.
        let value: &ort::value::DynValue = &outputs[i];
        if let Ok((_, data)) = value.try_extract_tensor::<f32>() {
            views.push(TensorView::new(name, shape, data)?);
        }
    }
    Ok(views)
}

impl Detector for OnnxDetector {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let image = ctx.frame.image.ok_or(Error::MissingImage {
            frame_index: ctx.frame.index,
        })?;
        self.detect_in_view(&image, ctx.upright, out)?;
        Ok(())
    }
}
