//! End-to-end integration tests of ardet; each file in this folder tests one behaviour. This
//! library holds what several of them share.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The workspace root.
pub const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// Builds the `ardet` binary (debug) and returns its path, found through cargo's JSON artifact
/// messages so that any target dir works.
pub fn ardet_binary() -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(WORKSPACE)
        .args([
            "build",
            "--quiet",
            "-p",
            "ardet-cli",
            "--bin",
            "ardet",
            "--message-format=json",
        ])
        .output()
        .expect("cargo build starts");
    assert!(
        output.status.success(),
        "cargo build failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "ardet")
        .find_map(|m| m["executable"].as_str().map(PathBuf::from))
        .expect("cargo reports the ardet executable")
}

/// The Python interpreter with the pinned reference packages: `$ARDET_PYTHON`, else the
/// workspace `.venv`, else `python3`. A missing interpreter makes the calling test fail.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("ARDET_PYTHON") {
        return p.into();
    }
    let venv = Path::new(WORKSPACE).join(".venv/bin/python");
    if venv.exists() {
        venv
    } else {
        "python3".into()
    }
}
