//! The layout rules of ARCHITECTURE.md, checked on the sources:
//! - within a crate, no two files import each other (`crate::a` or `super::…` paths in `b`
//!   that resolve to `a`'s module, and the other way round); a `mod`/`pub use` re-export in a
//!   `lib.rs`/`mod.rs` is a declaration, not an import, and test modules (`#[cfg(test)] mod
//!   tests`) are not part of the library's module graph;
//! - the crate dependency rules: the session format depends on no generator, harness or CLI;
//!   the generator on no harness or CLI; nothing but the CLI crate depends on the CLI crate;
//!   the C ABI on the pipeline only (no harness, generator, session format or CLI); the
//!   object stage on the core alone; the rerun logger on the pipeline's crates only (no harness,
//!   generator, session format, detector, evaluation or CLI); the Python package on anything
//!   but the CLI;
//! - the CLI is thin: `crates/cli/src` holds at most 1,350 lines of Rust (12 subcommands).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use ardet_tests::WORKSPACE;

/// The crates with their source folders.
const CRATES: [&str; 17] = [
    "crates/core",
    "crates/orient",
    "crates/scale",
    "crates/map",
    "crates/fuse",
    "crates/objects",
    "crates/detect",
    "crates/eval",
    "crates/session",
    "crates/experiment",
    "crates/cli",
    "crates/ardet",
    "crates/realdata",
    "crates/fuzz-targets",
    "crates/rerun",
    "synth",
    "python",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.map(|e| e.expect("entry").path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `render::light` for `src/render/light.rs`, `render` for `src/render/mod.rs`, `` for lib.rs.
fn module_path(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).expect("inside src");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" && stem != "main" {
        parts.push(stem.to_owned());
    }
    parts.join("::")
}

/// The code of a file without comments, string literals and its test module (crude but
/// enough for paths): what the shipped library's modules import.
fn code_only(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let mut in_str = false;
        let mut prev = ' ';
        for c in line.chars() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str {
                out.push(c);
            }
            prev = c;
        }
        out.push('\n');
    }
    out
}

/// Every module path a file refers to through `crate::…` or `super::…`, resolved to the
/// longest existing module; re-exports and `mod` lines of lib.rs/mod.rs are not imports.
fn imports(
    module: &str,
    is_parent: bool,
    code: &str,
    modules: &BTreeSet<String>,
) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let own: Vec<&str> = if module.is_empty() {
        Vec::new()
    } else {
        module.split("::").collect()
    };
    for line in code.lines() {
        let trimmed = line.trim_start();
        if is_parent && (trimmed.starts_with("pub use") || trimmed.starts_with("pub(crate) use")) {
            continue;
        }
        for (prefix, base) in [
            ("crate::", Vec::new()),
            ("super::", {
                let mut b = own.clone();
                b.pop();
                b
            }),
        ] {
            let mut rest = line;
            while let Some(i) = rest.find(prefix) {
                let after = &rest[i + prefix.len()..];
                let segs: Vec<&str> = after
                    .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .next()
                    .unwrap_or("")
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .collect();
                let mut path = base.clone();
                let mut best = None;
                for s in segs {
                    path.push(s);
                    let p = path.join("::");
                    if modules.contains(&p) {
                        best = Some(p);
                    }
                }
                if let Some(b) = best.or_else(|| (!base.is_empty()).then(|| base.join("::"))) {
                    if b != module {
                        found.insert(b);
                    }
                }
                rest = after;
            }
        }
    }
    found
}

#[test]
fn no_two_files_of_a_crate_import_each_other() {
    let mut pairs = Vec::new();
    for krate in CRATES {
        let src = Path::new(WORKSPACE).join(krate).join("src");
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        assert!(!files.is_empty(), "{krate}: no sources");
        let modules: BTreeMap<String, (bool, String)> = files
            .iter()
            .map(|f| {
                let name = f.file_name().expect("name").to_string_lossy();
                let is_parent = name == "mod.rs" || name == "lib.rs" || name == "main.rs";
                let code = code_only(&std::fs::read_to_string(f).expect("readable"));
                (module_path(&src, f), (is_parent, code))
            })
            .collect();
        let names: BTreeSet<String> = modules.keys().cloned().collect();
        let edges: BTreeMap<&String, BTreeSet<String>> = modules
            .iter()
            .map(|(m, (parent, code))| (m, imports(m, *parent, code, &names)))
            .collect();
        for (a, targets) in &edges {
            for b in targets {
                if a.as_str() < b.as_str() && edges.get(b).is_some_and(|t| t.contains(*a)) {
                    pairs.push(format!("{krate}: `{a}` and `{b}`"));
                }
            }
        }
    }
    assert!(
        pairs.is_empty(),
        "files that import each other:\n{}",
        pairs.join("\n")
    );
}

/// The `ardet-*` crates a manifest depends on (normal dependencies only).
fn dependencies(krate: &str) -> BTreeSet<String> {
    let text = std::fs::read_to_string(Path::new(WORKSPACE).join(krate).join("Cargo.toml"))
        .expect("manifest");
    let mut deps = BTreeSet::new();
    let mut section = String::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            section = line.to_owned();
        } else if section == "[dependencies]"
            && let Some((name, _)) = line.split_once('=')
        {
            let name = name.trim();
            if name.starts_with("ardet") {
                deps.insert(name.to_owned());
            }
        }
    }
    deps
}

#[test]
fn crate_dependencies_point_one_way() {
    let forbidden: [(&str, &[&str]); 10] = [
        ("crates/core", &["ardet-"]),
        // A stage crate depends on the core alone, never on a sibling stage.
        (
            "crates/objects",
            &[
                "ardet-orient",
                "ardet-scale",
                "ardet-map",
                "ardet-fuse",
                "ardet-detect",
                "ardet-eval",
                "ardet-session",
            ],
        ),
        (
            "crates/session",
            &[
                "ardet-synth",
                "ardet-experiment",
                "ardet-cli",
                "ardet-detect",
                "ardet-map",
            ],
        ),
        (
            "synth",
            &["ardet-experiment", "ardet-cli", "ardet-realdata"],
        ),
        (
            "crates/realdata",
            &["ardet-experiment", "ardet-cli", "ardet-detect", "ardet-map"],
        ),
        ("crates/experiment", &["ardet-cli"]),
        // The rerun logger sees what the pipeline sees: frames, outputs, the map, the objects.
        (
            "crates/rerun",
            &[
                "ardet-experiment",
                "ardet-cli",
                "ardet-synth",
                "ardet-session",
                "ardet-realdata",
                "ardet-eval",
                "ardet-detect",
            ],
        ),
        // The Python package is a front end like the CLI, never behind it.
        ("python", &["ardet-cli"]),
        ("crates/fuzz-targets", &["ardet-cli"]),
        // The C ABI wraps the pipeline only: no harness, generator, session format or CLI in
        // an app's library.
        (
            "crates/ffi",
            &[
                "ardet-experiment",
                "ardet-cli",
                "ardet-synth",
                "ardet-session",
                "ardet-realdata",
                "ardet-eval",
            ],
        ),
    ];
    let mut broken = Vec::new();
    for (krate, banned) in forbidden {
        for dep in dependencies(krate) {
            if banned.iter().any(|b| dep.starts_with(b)) {
                broken.push(format!("{krate} depends on {dep}"));
            }
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}

#[test]
fn the_cli_is_thin() {
    let mut files = Vec::new();
    // The shipped command line: `src/` (its integration tests, `crates/cli/tests/`, are not).
    rust_files(&Path::new(WORKSPACE).join("crates/cli/src"), &mut files);
    let lines: usize = files
        .iter()
        .map(|f| {
            std::fs::read_to_string(f)
                .expect("readable")
                .lines()
                .count()
        })
        .sum();
    // About 110 lines per subcommand (12 of them): clap arguments with their help, one call
    // into a library, printing.
    assert!(
        lines <= 1350,
        "crates/cli holds {lines} lines of Rust: move logic into the libraries"
    );
}
