//! # ardet-eval
//!
//! COCO bbox evaluation identical to pycocotools, COCO JSON IO, ablation harness.
#![deny(missing_docs)]
