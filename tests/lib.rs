//! End-to-end integration tests of ardet; each file in this folder tests one behaviour. This
//! library holds what several of them share.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The workspace root.
pub const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// Builds the `ardet` binary (debug) once per test process and returns its path, found
/// through cargo's JSON artifact messages so that any target dir works.
///
/// `ARDET_BINARY=/path/to/ardet` runs that build instead (e.g. an older commit's, to record
/// the digests of `outputs_unchanged.rs`).
pub fn ardet_binary() -> PathBuf {
    static BINARY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BINARY
        .get_or_init(|| match std::env::var_os("ARDET_BINARY") {
            Some(path) => PathBuf::from(path),
            None => build_ardet_binary(),
        })
        .clone()
}

fn build_ardet_binary() -> PathBuf {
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

/// SplitMix64: a tiny seeded generator, so generated test data never changes with a
/// dependency upgrade.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
}

/// Every file below `dir` with its bytes, by path relative to `dir`, the marker of a committed
/// output folder (`.ardet-output`, not an output of any command) left out.
pub fn output_files(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("readable dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.file_name().is_some_and(|n| n != ".ardet-output") {
                let name = path
                    .strip_prefix(dir)
                    .expect("inside")
                    .display()
                    .to_string();
                out.insert(name, std::fs::read(&path).expect("readable file"));
            }
        }
    }
    out
}

/// What the command-line tests share: running the binary, and the data folders beside the
/// workspace (`../shared/realdata`, `../shared/assets`), whose absence fails the test.
pub mod cli {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    /// Runs `ardet ARGS`: exit code, stdout, stderr.
    pub fn ardet(args: &[&str]) -> (i32, String, String) {
        let out = Command::new(super::ardet_binary())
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
        let p = Path::new(super::WORKSPACE).join("../shared").join(name);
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
}

/// Marks the start of the objects table in `ardet ablation`'s output (issue 11).
pub const OBJECTS_TABLE_START: &str = "Objects: the object stage after ALL";

/// Splits `results.json` of `ardet ablation` into the document as it was before issue 11
/// added the object stage (its last key, `"objects"`, removed: exactly the bytes serde wrote
/// without it) and the text of that key's value (empty when there is none).
pub fn split_objects_key(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let key = b",\n  \"objects\": ";
    match bytes.windows(key.len()).position(|w| w == key) {
        Some(i) => {
            let mut before = bytes[..i].to_vec();
            before.extend_from_slice(b"\n}");
            let value = bytes[i + key.len()..bytes.len().saturating_sub(2)].to_vec();
            (before, value)
        }
        None => (bytes.to_vec(), Vec::new()),
    }
}

/// Splits `ardet ablation`'s standard output into the text without the objects table and the
/// table itself (a block ending in a blank line).
pub fn split_objects_table(text: &str) -> (String, String) {
    match text.find(OBJECTS_TABLE_START) {
        Some(start) => {
            let (start, end) = match text[start..].find("\n\n") {
                Some(e) => (start, start + e + 2),
                // The last block: its separating blank line goes with it.
                None => (
                    start - usize::from(text[..start].ends_with("\n\n")),
                    text.len(),
                ),
            };
            (
                format!("{}{}", &text[..start], &text[end..]),
                text[start..end].to_owned(),
            )
        }
        None => (text.to_owned(), String::new()),
    }
}
