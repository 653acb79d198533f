//! `ORT_DYLIB_PATH` pointing at a missing file is a clear error that says how to install the
//! library. The check runs in a child process (this test binary re-run with the variable set),
//! so no other test's environment changes.
#![cfg(feature = "onnx")]

mod common;

use anyhow::{Result, ensure};
use ardet_detect::{Error, OnnxDetector};

const CHILD: &str = "ARDET_DETECT_CHILD";
const MISSING: &str = "/nonexistent/libonnxruntime.so.1.31.1";

#[test]
fn ort_dylib_path_pointing_nowhere_is_a_clear_error() -> Result<()> {
    if std::env::var_os(CHILD).is_some() {
        let err = OnnxDetector::from_file(common::fixtures().join("tiny_yolox.onnx"))
            .expect_err("ORT_DYLIB_PATH names a missing file");
        let msg = err.to_string();
        assert!(matches!(err, Error::RuntimeNotFound { .. }), "{msg}");
        assert!(msg.contains(&format!("ORT_DYLIB_PATH={MISSING}")), "{msg}");
        assert!(msg.contains("pip install onnxruntime==1.31.1"), "{msg}");
        return Ok(());
    }
    let output = std::process::Command::new(std::env::current_exe()?)
        .args([
            "--exact",
            "ort_dylib_path_pointing_nowhere_is_a_clear_error",
            "--nocapture",
        ])
        .env(CHILD, "1")
        .env("ORT_DYLIB_PATH", MISSING)
        .output()?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    ensure!(
        output.status.success() && stdout.contains("1 passed"),
        "child failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    Ok(())
}
