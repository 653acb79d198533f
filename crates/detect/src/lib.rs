//! # ardet-detect
//!
//! [`ardet_core::Detector`] implementations. Behind feature `onnx`, [`OnnxDetector`] runs any
//! COCO-80 ONNX detector of three common export layouts through ONNX Runtime (loaded at run
//! time, nothing downloaded at build time): Ultralytics YOLOv8/YOLO11 `[1, 84, N]`, YOLOX
//! `[1, N, 85]` and the TensorFlow Object Detection API SSD export the paper used
//! (`detection_boxes`, `detection_classes`, `detection_scores`, `num_detections`).
//!
//! Per frame, the detector warps the original image through `tensor_from_upright ·
//! upright_from_original` straight into its input tensor with `ardet-orient`'s fused warp
//! (rotation, letterbox, channel order and normalisation in one bilinear pass, DESIGN §5.1),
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
//! Where DESIGN is silent: the per-family preprocessing and post-processing defaults follow
//! each family's reference export ([`InputSpec::for_layout`], [`Postprocess::for_layout`]);
//! boxes map back through the exact inverse of the resampling
//! ([`ardet_orient::Letterbox::src_from_tensor`]); a box that is empty after clamping to the
//! canvas is dropped; when the frame needs no rotation (`upright_from_original = I`), the
//! tensor is written by a separable resize that reproduces `cv2.resize(INTER_LINEAR)`
//! bit for bit instead of the general warp, because dynamically quantised models move their
//! scores by several hundredths under one-grey-level differences and the shared models'
//! references were made with OpenCV; SSD class ids outside the 80 COCO detection categories are skipped.
#![deny(missing_docs)]

mod decode;
mod error;
mod input;
mod nms;
#[cfg(feature = "onnx")]
mod onnx;
#[cfg(feature = "onnx")]
mod resize;
#[cfg(feature = "onnx")]
mod runtime;

pub use decode::{
    COCO_CLASSES, Candidate, DecoderBinding, OutputLayout, SsdOutputs, TensorView, YOLOX_STRIDES,
    decode_tf_ssd, decode_ultralytics, decode_yolox, describe_outputs,
};
pub use error::{Error, Result};
pub use input::{ElementType, InputSpec, Resize};
pub use nms::{Nms, PAPER_TOP_K, Postprocess, suppress};
#[cfg(feature = "onnx")]
pub use onnx::{DEFAULT_DYNAMIC_INPUT_SIZE, OnnxDetector, OnnxDetectorBuilder, OptimizationLevel};
#[cfg(feature = "onnx")]
pub use runtime::{ONNXRUNTIME_VERSION, find_runtime, loaded_runtime};
