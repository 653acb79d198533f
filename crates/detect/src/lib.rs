//! # ardet-detect
//!
//! [`ardet_core::Detector`] implementations. Behind feature `onnx`, [`OnnxDetector`] runs any
//! COCO-80 ONNX detector of three common export layouts through ONNX Runtime (loaded at run
//! time, nothing downloaded at build time): Ultralytics YOLOv8/YOLO11 `[1, 84, N]`, YOLOX
//! `[1, N, 85]` and the TensorFlow Object Detection API SSD export the paper used
//! (`detection_boxes`, `detection_classes`, `detection_scores`, `num_detections`). Each layout
//! is a detector family ([`DetectorFamily`], one file each, listed in [`FAMILIES`]; see
//! [Detector families](#detector-families)).
//!
//! Per frame, the detector warps the original image through `tensor_from_upright ·
//! upright_from_original` straight into its input tensor with `ardet-orient`'s fused warp
//! (rotation, letterbox, channel order and normalisation in one bilinear pass, spec §5.1),
//! runs the model, decodes, applies the score threshold, NMS and top-K (the paper keeps 10),
//! maps the boxes back into the upright frame's pixels and clamps them to its canvas.
//!
//! The decoders ([`DecoderBinding`], [`decode_ultralytics`], [`decode_yolox`],
//! [`decode_tf_ssd`]), the NMS ([`suppress`]) and the preprocessing geometry ([`InputSpec`])
//! are pure functions on slices, available without the `onnx` feature:
//!
//! ```
//! use ardet_core::Category;
//! use ardet_detect::{Nms, Postprocess, TensorView, DecoderBinding, OutputLayout, suppress};
//!
//! // An Ultralytics output [1, 84, 2] holding two overlapping chairs.
//! let n = 2;
//! let mut data = vec![0.0f32; 84 * n];
//! for (i, (cx, p)) in [(50.0, 0.9), (52.0, 0.6)].into_iter().enumerate() {
//!     data[i] = cx; // cx
//!     data[n + i] = 40.0; // cy
//!     data[2 * n + i] = 20.0; // w
//!     data[3 * n + i] = 30.0; // h
//!     data[(4 + Category::from_name("chair")?.index()) * n + i] = p;
//! }
//! let shape = [1, 84, n];
//! let outputs = [TensorView::new("output0", &shape, &data)?];
//! let binding = DecoderBinding::select(&outputs, (320, 320))?;
//! assert_eq!(binding.layout, OutputLayout::Ultralytics);
//!
//! let post = Postprocess::for_layout(&binding.layout);
//! let mut candidates = Vec::new();
//! binding.decode(&outputs, (320, 320), post.score_threshold, &mut candidates)?;
//! let mut kept = Vec::new();
//! let nms = Nms { iou_threshold: 0.5, class_agnostic: false };
//! suppress(&mut candidates, Some(&nms), post.top_k, &mut kept);
//! assert_eq!(kept.len(), 1);
//! assert_eq!((kept[0].x0, kept[0].y0, kept[0].x1, kept[0].y1), (40.0, 25.0, 60.0, 55.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With the `onnx` feature (the ONNX Runtime library must be installed, e.g.
//! `pip install onnxruntime==1.31.1`):
//!
//! ```no_run
//! # #[cfg(feature = "onnx")] {
//! use ardet_detect::OnnxDetector;
//! let mut detector = OnnxDetector::builder()
//!     .with_intra_threads(2)?
//!     .with_top_k(10)?
//!     .commit_from_file("yolox_nano_416.onnx")?;
//! # let pixels = vec![0u8; 3 * 640 * 480];
//! let image = ardet_core::ImageView::rgb8(&pixels, 640, 480)?;
//! let mut detections = Vec::new();
//! detector.detect_image(&image, &mut detections)?;
//! # }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Where the paper is silent: the per-family preprocessing and post-processing defaults follow
//! each family's reference export ([`InputSpec::for_layout`], [`Postprocess::for_layout`]);
//! boxes map back through the exact inverse of the resampling
//! ([`ardet_orient::Letterbox::src_from_tensor`]); a box that is empty after clamping to the
//! canvas is dropped; when the frame needs no rotation (`upright_from_original = I`), the
//! tensor is written by a separable resize that reproduces `cv2.resize(INTER_LINEAR)`
//! bit for bit instead of the general warp, because dynamically quantised models move their
//! scores by several hundredths under one-grey-level differences and the shared models'
//! references were made with OpenCV; SSD class ids outside the 80 COCO detection categories are skipped.
//!
//! ## Detector families
//!
//! A family is one export format, described by one type implementing [`DetectorFamily`]: the
//! names `--layout` accepts ([`DetectorFamily::name`], [`DetectorFamily::aliases`]:
//! `ultralytics | yolov8 | yolo11 | yolox | tf-ssd | ssd`), how its outputs are recognised
//! ([`DetectorFamily::recognise`], by name or by shape) and bound for an explicit override
//! ([`DetectorFamily::bind`]), its input tensor ([`DetectorFamily::input_spec`]: size, channel
//! order, normalisation, letterbox or stretch), its decoder ([`DetectorFamily::decode`]: raw
//! output tensors → [`Candidate`]s in input-tensor pixels) and its post-processing defaults
//! ([`DetectorFamily::postprocess`]: score threshold, NMS, top-K). The built-in families are
//! `src/families/ultralytics.rs`, `src/families/yolox.rs` and `src/families/tf_ssd.rs`. The
//! registry [`FAMILIES`] (a `static` slice of `&dyn DetectorFamily`) is what the automatic
//! choice ([`DecoderBinding::select`]), `--layout` parsing ([`OutputLayout`]'s `FromStr`) and
//! the error messages listing valid names and rejection reasons iterate; [`OutputLayout`] is a
//! copyable handle to one family, and [`InputSpec::for_layout`] and [`Postprocess::for_layout`]
//! ask it for its defaults. No other code names a family.
//!
//! ### Adding a family
//!
//! 1. Write `src/families/<family>.rs` (start from the closest built-in one): a type (usually
//!    a unit struct) implementing [`DetectorFamily`], the decoding maths as a public function on
//!    [`TensorView`]s (`decode_<family>`, re-exported from this crate, so it is usable and
//!    testable without ONNX Runtime) that [`DetectorFamily::decode`] calls with the outputs
//!    [`DetectorFamily::bind`] chose ([`BoundOutputs::get`] by role), and the family's
//!    [`InputSpec`] preset. Read values through [`TensorView::value`], which rejects NaN and
//!    infinities naming the output and the index. No [`OutputLayout`] constant is needed (the
//!    built-in ones, [`OutputLayout::Ultralytics`] etc., are kept for existing callers).
//! 2. In `src/families/mod.rs`: its `mod` line and one entry in [`FAMILIES`]. Registry order
//!    matters only for recognition (a match by output names wins over any match by shape; among
//!    shape matches the earlier entry wins) and for the order of names and reasons in messages.
//!    Nothing else changes: `--layout <family>` parses, the error for an unknown layout lists it,
//!    and [`OnnxDetector`] picks it for a model whose outputs it recognises.
//! 3. Tests, as for the built-in families:
//!    - in the family's file, unit tests decoding hand-built tensors ([`TensorView::new`]) into
//!      boxes computed by hand, and its shape errors;
//!    - a tiny ONNX model, the worked example being `fixtures/onnx/`: `make_tiny_models.py`
//!      writes `tiny_ultralytics.onnx`, `tiny_yolox.onnx`, `tiny_ssd.onnx` (and
//!      `tiny_unsupported.onnx`, `tiny_huge_input.onnx` for the error paths) with
//!      `constant_model(...)`, graphs that ignore their pixels and return constant tensors of
//!      the family's output names and shapes (one even declares a wrong shape, to check that
//!      recognition uses the shapes actually returned). Add a function there for the new
//!      family, run `.venv/bin/python fixtures/onnx/make_tiny_models.py` (deterministic bytes),
//!      commit `tiny_<family>.onnx`, and add to `crates/detect/tests/tiny_models.rs` a test that
//!      loads it with [`OnnxDetector::from_file`], asserts `detector.layout()` is the new
//!      family (recognition from real outputs) and checks every detection against boxes
//!      computed by hand through the family's letterbox back into the image, as
//!      `ultralytics_layout_decodes_exactly_through_a_centred_letterbox` does for
//!      `tiny_ultralytics.onnx`; a `with_layout` override that does not fit another family's
//!      model should fail with the family's reason;
//!    - the registry-wide unit tests (`src/family.rs`) then check that its names and aliases
//!      are unique and parse back to it and that its defaults validate.
//!
//! The trait is public, so a family can also be tried out of tree first: any
//! `&'static dyn DetectorFamily` binds through [`OutputLayout::new`] (only [`FAMILIES`] take
//! part in the automatic choice and in parsing). An end-to-end export with NMS inside, one
//! output `[1, N, 6]` of rows `x0, y0, x1, y1, score, class`:
//!
//! ```
//! use ardet_core::Category;
//! use ardet_detect::{
//!     BoundOutputs, Candidate, DecoderBinding, DetectorFamily, InputSpec, OutputLayout,
//!     PAPER_TOP_K, Postprocess, TensorView,
//! };
//!
//! #[derive(Debug)]
//! struct Corners;
//!
//! impl DetectorFamily for Corners {
//!     fn name(&self) -> &'static str {
//!         "corners"
//!     }
//!
//!     fn bind(&self, outputs: &[TensorView<'_>], _: (u32, u32)) -> Result<Vec<usize>, String> {
//!         outputs
//!             .iter()
//!             .position(|t| matches!(t.shape, [1, _, 6]))
//!             .map(|i| vec![i])
//!             .ok_or_else(|| "corners needs an output [1, N, 6]".into())
//!     }
//!
//!     fn input_spec(&self, width: u32, height: u32) -> InputSpec {
//!         InputSpec::ultralytics(width, height)
//!     }
//!
//!     fn decode(
//!         &self,
//!         outputs: &BoundOutputs<'_, '_>,
//!         _input_size: (u32, u32),
//!         score_threshold: f32,
//!         out: &mut Vec<Candidate>,
//!     ) -> ardet_detect::Result<()> {
//!         let t = outputs.get(0)?;
//!         for row in 0..t.shape[1] {
//!             let v = |k| t.value(6 * row + k);
//!             let (score, class) = (v(4)?, v(5)?);
//!             let Some(label) = Category::from_index(class as usize) else {
//!                 continue;
//!             };
//!             if score > score_threshold {
//!                 let (x0, y0, x1, y1) = (v(0)?, v(1)?, v(2)?, v(3)?);
//!                 out.push(Candidate { x0, y0, x1, y1, label, score });
//!             }
//!         }
//!         Ok(())
//!     }
//!
//!     fn postprocess(&self) -> Postprocess {
//!         Postprocess { score_threshold: 0.25, nms: None, top_k: PAPER_TOP_K }
//!     }
//! }
//!
//! static CORNERS: Corners = Corners;
//! let layout = OutputLayout::new(&CORNERS);
//! let shape = [1, 2, 6];
//! let data = [10.0, 20.0, 30.0, 40.0, 0.9, 56.0, 0.0, 0.0, 5.0, 5.0, 0.1, 0.0];
//! let outputs = [TensorView::new("output0", &shape, &data)?];
//! let binding = DecoderBinding::bind(layout, &outputs, (320, 320))?;
//! let mut candidates = Vec::new();
//! let threshold = layout.family().postprocess().score_threshold;
//! binding.decode(&outputs, (320, 320), threshold, &mut candidates)?;
//! assert_eq!(candidates.len(), 1);
//! assert_eq!(candidates[0].label, Category::from_name("chair")?);
//! // Not registered: the automatic choice does not know it, nor does `--layout`.
//! assert!(DecoderBinding::select(&outputs, (320, 320)).is_err());
//! assert!("corners".parse::<OutputLayout>().is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod binding;
mod decode;
mod error;
mod families;
mod family;
mod input;
mod nms;
#[cfg(feature = "onnx")]
mod onnx;
#[cfg(feature = "onnx")]
mod resize;
#[cfg(feature = "onnx")]
mod runtime;

pub use binding::DecoderBinding;
pub use decode::{COCO_CLASSES, Candidate, TensorView, describe_outputs};
pub use error::{Error, Result};
pub use families::FAMILIES;
pub use families::tf_ssd::{SsdOutputs, decode_tf_ssd};
pub use families::ultralytics::decode_ultralytics;
pub use families::yolox::{YOLOX_STRIDES, decode_yolox};
pub use family::{BoundOutputs, DetectorFamily, OutputLayout, Recognition};
pub use input::{ElementType, InputSpec, Resize};
pub use nms::{Nms, PAPER_TOP_K, Postprocess, suppress};
#[cfg(feature = "onnx")]
pub use onnx::{DEFAULT_DYNAMIC_INPUT_SIZE, OnnxDetector, OnnxDetectorBuilder, OptimizationLevel};
#[cfg(feature = "onnx")]
pub use runtime::{ONNXRUNTIME_VERSION, find_runtime, loaded_runtime};
