//! # ardet-detect
//!
//! Detector implementations; ONNX Runtime backend behind feature onnx.
#![deny(missing_docs)]
