//! Finding and loading the ONNX Runtime shared library (feature `onnx`).
//!
//! `ort` is built with `load-dynamic`: nothing is downloaded or linked at build time, and the
//! library (ONNX Runtime 1.31, as shipped in the `onnxruntime==1.31.1` PyPI wheel at
//! `onnxruntime/capi/libonnxruntime.so.1.31.1`) is loaded when the first detector is built.
//! [`find_runtime`] looks, in order, at: an explicit path; `ORT_DYLIB_PATH`; a `.venv` in the
//! current directory or any parent of it, of the executable, or of this workspace; the
//! `onnxruntime` package of the Python in `ARDET_PYTHON`, `python3` or `python` (and that
//! Python's site and user-site directories, where pip installs).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

use crate::error::{Error, Result};

/// The ONNX Runtime version ardet is built and tested against.
pub const ONNXRUNTIME_VERSION: &str = "1.31.1";

/// One loaded runtime per process: `ort` allows a single environment.
static ENVIRONMENT: OnceLock<(ort::environment::Environment, PathBuf)> = OnceLock::new();
static INIT: Mutex<()> = Mutex::new(());

/// Whether `name` is the ONNX Runtime library itself (not a provider plug-in).
fn is_runtime_library(name: &str) -> bool {
    name == "libonnxruntime.so"
        || name.starts_with("libonnxruntime.so.")
        || (name.starts_with("libonnxruntime.") && name.ends_with(".dylib"))
        || name == "onnxruntime.dll"
}

/// The runtime library inside an `onnxruntime` Python package directory, if there is one
/// (the versioned file when several names exist).
fn library_in_package(package_dir: &Path) -> Option<PathBuf> {
    let capi = package_dir.join("capi");
    let mut found: Vec<PathBuf> = std::fs::read_dir(&capi)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(is_runtime_library))
        .map(|e| e.path())
        .collect();
    // Longest name first: `libonnxruntime.so.1.31.1` before `libonnxruntime.so`.
    found.sort_by_key(|p| std::cmp::Reverse(p.as_os_str().len()));
    found.into_iter().next()
}

/// `site-packages` directories under a virtual environment or prefix (`lib/python3.*/`).
fn site_packages_under(prefix: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    for lib in ["lib", "lib64"] {
        let Ok(entries) = std::fs::read_dir(prefix.join(lib)) else {
            continue;
        };
        let mut pythons: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .filter(|e| {
                e.file_name()
                    .to_str()
                    .is_some_and(|n| n.starts_with("python"))
            })
            .map(|e| e.path().join("site-packages"))
            .collect();
        pythons.sort();
        dirs.extend(pythons);
    }
    // Windows virtual environments.
    dirs.push(prefix.join("Lib").join("site-packages"));
    dirs
}

/// Asks a Python interpreter where `onnxruntime` and its site directories are.
fn python_package_dirs(python: &str) -> Vec<PathBuf> {
    const SCRIPT: &str = "import site, sys\n\
        dirs = list(getattr(site, 'getsitepackages', lambda: [])()) + [site.getusersitepackages()]\n\
        try:\n    import onnxruntime, os\n    dirs.insert(0, os.path.dirname(os.path.dirname(onnxruntime.__file__)))\n\
        except Exception:\n    pass\n\
        print('\\n'.join(dirs))";
    match Command::new(python).args(["-c", SCRIPT]).output() {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| !l.is_empty())
            .map(PathBuf::from)
            .collect(),
        _ => Vec::new(),
    }
}

/// Every `.venv` from `start` up to the filesystem root.
fn venvs_above(start: &Path, out: &mut Vec<PathBuf>) {
    for dir in start.ancestors() {
        let venv = dir.join(".venv");
        if venv.is_dir() && !out.contains(&venv) {
            out.push(venv);
        }
    }
}

/// The ONNX Runtime library to load: `explicit` if given (it must exist), else
/// `ORT_DYLIB_PATH` if set (it must exist), else the first library discovery finds (see the
/// module docs). Fails with [`Error::RuntimeNotFound`], listing every place it looked and how
/// to install the library.
pub fn find_runtime(explicit: Option<&Path>) -> Result<PathBuf> {
    let not_found = |searched: &[PathBuf]| Error::RuntimeNotFound {
        searched: searched
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join("; "),
    };
    if let Some(path) = explicit {
        return if path.is_file() {
            Ok(path.to_path_buf())
        } else {
            Err(not_found(&[path.to_path_buf()]))
        };
    }
    if let Some(path) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(not_found(&[PathBuf::from(format!(
                "ORT_DYLIB_PATH={}",
                path.display()
            ))]))
        };
    }
    let mut venvs = Vec::new();
    if let Ok(cwd) = std::env::current_dir() {
        venvs_above(&cwd, &mut venvs);
    }
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        venvs_above(&exe_dir, &mut venvs);
    }
    venvs_above(Path::new(env!("CARGO_MANIFEST_DIR")), &mut venvs);
    let mut package_parents: Vec<PathBuf> =
        venvs.iter().flat_map(|v| site_packages_under(v)).collect();
    let mut pythons: Vec<String> = Vec::new();
    if let Some(p) = std::env::var_os("ARDET_PYTHON").filter(|p| !p.is_empty()) {
        pythons.push(p.to_string_lossy().into_owned());
    }
    pythons.extend(["python3".to_owned(), "python".to_owned()]);
    let mut searched = Vec::new();
    for parent in &package_parents {
        let package = parent.join("onnxruntime");
        if let Some(lib) = library_in_package(&package) {
            return Ok(lib);
        }
        searched.push(package.join("capi"));
    }
    for python in &pythons {
        package_parents = python_package_dirs(python);
        for parent in &package_parents {
            let package = parent.join("onnxruntime");
            if let Some(lib) = library_in_package(&package) {
                return Ok(lib);
            }
            let capi = package.join("capi");
            if !searched.contains(&capi) {
                searched.push(capi);
            }
        }
    }
    if searched.is_empty() {
        searched.push(PathBuf::from("ORT_DYLIB_PATH (unset)"));
    }
    Err(not_found(&searched))
}

/// The process's ONNX Runtime environment, loading the library on first use (see
/// [`find_runtime`] for `explicit`). The first library loaded serves the whole process: a later
/// call with another path still checks that the path exists, then reuses it.
pub(crate) fn environment(
    explicit: Option<&Path>,
) -> Result<&'static ort::environment::Environment> {
    if let Some((env, _)) = ENVIRONMENT.get() {
        if let Some(path) = explicit
            && !path.is_file()
        {
            return Err(Error::RuntimeNotFound {
                searched: path.display().to_string(),
            });
        }
        return Ok(env);
    }
    let path = find_runtime(explicit)?;
    let _guard = INIT.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((env, _)) = ENVIRONMENT.get() {
        return Ok(env);
    }
    let load_error = |reason: String| Error::RuntimeLoad {
        path: path.clone(),
        reason,
    };
    let env = ort::init_from(&path)
        .map_err(|e| load_error(e.to_string()))?
        .with_name("ardet")
        .with_telemetry(false)
        .build()
        .map_err(|e| load_error(e.to_string()))?;
    Ok(&ENVIRONMENT.get_or_init(|| (env, path)).0)
}

/// The library the process loaded, once a detector has been built.
pub fn loaded_runtime() -> Option<&'static Path> {
    ENVIRONMENT.get().map(|(_, p)| p.as_path())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_runtime_library_names() {
        assert!(is_runtime_library("libonnxruntime.so.1.31.1"));
        assert!(is_runtime_library("libonnxruntime.so"));
        assert!(is_runtime_library("libonnxruntime.1.31.1.dylib"));
        assert!(is_runtime_library("onnxruntime.dll"));
        assert!(!is_runtime_library("libonnxruntime_providers_shared.so"));
        assert!(!is_runtime_library("onnxruntime_pybind11_state.so"));
    }

    #[test]
    fn explicit_missing_path_is_a_clear_error() {
        let err = find_runtime(Some(Path::new("/nonexistent/libonnxruntime.so.1.31.1")))
            .expect_err("a missing file must not be found");
        let msg = err.to_string();
        assert!(matches!(err, Error::RuntimeNotFound { .. }), "{msg}");
        assert!(msg.contains("pip install onnxruntime==1.31.1"), "{msg}");
        assert!(msg.contains("ORT_DYLIB_PATH"), "{msg}");
        assert!(
            msg.contains("/nonexistent/libonnxruntime.so.1.31.1"),
            "{msg}"
        );
    }

    #[test]
    fn finds_the_library_inside_a_wheel_layout() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let capi = dir.join("onnxruntime").join("capi");
        std::fs::create_dir_all(&capi).unwrap();
        std::fs::write(capi.join("libonnxruntime_providers_shared.so"), b"x").unwrap();
        std::fs::write(capi.join("libonnxruntime.so.1.31.1"), b"x").unwrap();
        let found = library_in_package(&dir.join("onnxruntime")).unwrap();
        assert_eq!(found, capi.join("libonnxruntime.so.1.31.1"));
    }
}
