//! A file that is not an ONNX Runtime library is a clear error, and the process recovers: the
//! next build with the real library works. One test per binary, so no other test has loaded
//! the library first.
#![cfg(feature = "onnx")]

mod common;

use anyhow::Result;
use ardet_detect::{Error, OnnxDetector, loaded_runtime};

#[test]
fn a_bad_library_file_fails_clearly_then_the_real_one_loads() -> Result<()> {
    let dir = tempfile::tempdir()?;
    let fake = dir.path().join("libonnxruntime.so.1.31.1");
    std::fs::write(&fake, b"not a shared library")?;
    let model = common::fixtures().join("tiny_yolox.onnx");
    let err = OnnxDetector::builder()
        .with_dylib_path(&fake)
        .commit_from_file(&model)
        .expect_err("not a library");
    let msg = err.to_string();
    assert!(matches!(err, Error::RuntimeLoad { .. }), "{msg}");
    assert!(msg.contains(&fake.display().to_string()), "{msg}");
    assert!(msg.contains("onnxruntime==1.31.1"), "{msg}");
    assert!(loaded_runtime().is_none());

    let detector = OnnxDetector::from_file(&model)?;
    assert!(loaded_runtime().is_some(), "{detector:?}");
    Ok(())
}
