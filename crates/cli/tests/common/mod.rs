//! What the command-line tests share: running the binary, and the data folders beside the
//! workspace (`../shared/realdata`, `../shared/assets`), whose absence fails the test.

#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `ardet ARGS`: exit code, stdout, stderr.
pub fn ardet(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ardet"))
        .args(args)
        .output()
        .expect("the ardet binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `../shared/<name>` beside the workspace, which must hold `index.json`.
fn shared(name: &str, what: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared")
        .join(name);
    assert!(
        p.join("index.json").is_file(),
        "{what} is missing: this test reads {} (../shared/{name} beside the workspace; never \
         copied into the repository)",
        p.display()
    );
    p
}

/// The real RGB-D frames (research-only).
pub fn realdata() -> PathBuf {
    shared("realdata", "the realdata folder")
}

/// The textured asset library.
pub fn assets() -> PathBuf {
    shared("assets", "the asset library")
}
