//! Output folders that appear whole or not at all.
//!
//! Every command that writes a folder (`--out`) writes into a staging folder beside it,
//! `.<name>.staging-<pid>`, and only when everything succeeded swaps it into place: on Linux
//! with one `renameat2(RENAME_EXCHANGE)` (atomic: a reader or a `kill -9` sees the old folder
//! or the new one, never a mix and never neither), elsewhere with two renames (the old folder
//! survives as `.<name>.old-<pid>` if the process dies between them). A failure, a panic or a
//! kill before that leaves the previous output untouched; the staging folder is removed on
//! failure (a killed process leaves it behind, under its dot-name, never under `--out`).
//!
//! A folder is only replaced when it is empty or was written by ardet (it holds the marker
//! file [`MARKER`]); anything else needs `--force`, so `--out ~` cannot wipe a home folder.
//! The output may never be, or contain, one of the command's inputs.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// The file every committed output folder holds: the command that wrote it.
pub const MARKER: &str = ".ardet-output";

/// A staging folder for one command's output; see the module docs.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Prepares to write `target`: checks that it may be replaced (empty, absent, or an ardet
    /// output; anything with `force`), that it is not one of `inputs` or a folder above one,
    /// and creates the empty staging folder beside it.
    pub fn new(target: &Path, force: bool, inputs: &[&Path]) -> anyhow::Result<StagedDir> {
        let name = target
            .file_name()
            .with_context(|| format!("--out {}: needs a folder name", target.display()))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.exists() {
            if !target.is_dir() {
                bail!("--out {}: exists and is not a folder", target.display());
            }
            let mut entries = std::fs::read_dir(target)
                .with_context(|| format!("--out {}: cannot list it", target.display()))?;
            let empty = entries.next().is_none();
            if !empty && !force && !target.join(MARKER).is_file() {
                bail!(
                    "--out {}: refusing to replace a folder that ardet did not write (it holds no \
                     {MARKER}); choose an empty or new folder, or pass --force to replace it",
                    target.display()
                );
            }
        }
        std::fs::create_dir_all(&parent)
            .with_context(|| format!("creating {}", parent.display()))?;
        let canonical_target = std::fs::canonicalize(&parent)
            .with_context(|| format!("resolving {}", parent.display()))?
            .join(&name);
        for input in inputs {
            let Ok(input) = std::fs::canonicalize(input) else {
                continue;
            };
            if input.starts_with(&canonical_target) {
                bail!(
                    "--out {} would replace the input {}: choose another output folder",
                    target.display(),
                    input.display()
                );
            }
        }
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging)
                .with_context(|| format!("removing a stale {}", staging.display()))?;
        }
        std::fs::create_dir(&staging).with_context(|| format!("creating {}", staging.display()))?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where the command writes now.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the output will be once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The final name of `staged`, a path inside [`StagedDir::path`], for messages.
    pub fn final_name(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(&self.staging) {
            Ok(rel) => self.target.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Writes the marker, flushes every file to disk and swaps the staging folder into place.
    pub fn commit(mut self, command: &str) -> anyhow::Result<PathBuf> {
        let marker = self.staging.join(MARKER);
        let mut f = std::fs::File::create(&marker)
            .with_context(|| format!("writing {}", marker.display()))?;
        f.write_all(format!("written by `ardet {command}`\n").as_bytes())
            .with_context(|| format!("writing {}", marker.display()))?;
        sync_tree(&self.staging)?;
        let parent = self
            .staging
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf();
        if self.target.exists() {
            swap_into_place(&self.staging, &self.target)?;
            // `staging` now holds the previous output.
            std::fs::remove_dir_all(&self.staging)
                .with_context(|| format!("removing the previous {}", self.staging.display()))?;
        } else {
            std::fs::rename(&self.staging, &self.target).with_context(|| {
                format!(
                    "moving {} to {}",
                    self.staging.display(),
                    self.target.display()
                )
            })?;
        }
        sync_dir(&parent)?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: a failed command leaves nothing under `--out` whatever happens here.
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// fsync of every file and folder below `dir`, then of `dir` itself.
fn sync_tree(dir: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))? {
        let path = entry
            .with_context(|| format!("listing {}", dir.display()))?
            .path();
        if path.is_dir() {
            sync_tree(&path)?;
        } else {
            std::fs::File::open(&path)
                .and_then(|f| f.sync_all())
                .with_context(|| format!("syncing {}", path.display()))?;
        }
    }
    sync_dir(dir)
}

/// fsync of a folder, so that the names in it survive a power cut.
pub fn sync_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::File::open(dir)
        .and_then(|f| f.sync_all())
        .with_context(|| format!("syncing {}", dir.display()))
}

#[cfg(target_os = "linux")]
fn swap_into_place(staging: &Path, target: &Path) -> anyhow::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| CString::new(p.as_os_str().as_bytes()).context("a path holds a NUL byte");
    let (a, b) = (c(staging)?, c(target)?);
    // SAFETY: both are valid NUL-terminated paths that outlive the call; AT_FDCWD makes them
    // relative to the working folder like every other path here.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        return Ok(());
    }
    let err = std::io::Error::last_os_error();
    match err.raw_os_error() {
        // A file system without RENAME_EXCHANGE: fall back to two renames.
        Some(libc::EINVAL) | Some(libc::ENOSYS) => swap_with_two_renames(staging, target),
        _ => Err(err)
            .with_context(|| format!("swapping {} into {}", staging.display(), target.display())),
    }
}

#[cfg(not(target_os = "linux"))]
fn swap_into_place(staging: &Path, target: &Path) -> anyhow::Result<()> {
    swap_with_two_renames(staging, target)
}

/// target → `.name.old-pid`, staging → target, old → staging (so the caller removes it).
fn swap_with_two_renames(staging: &Path, target: &Path) -> anyhow::Result<()> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let old = staging.with_file_name(format!(".{name}.old-{}", std::process::id()));
    std::fs::rename(target, &old).with_context(|| format!("moving {} aside", target.display()))?;
    std::fs::rename(staging, target)
        .with_context(|| format!("moving {} to {}", staging.display(), target.display()))?;
    std::fs::rename(&old, staging)
        .with_context(|| format!("moving {} to {}", old.display(), staging.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) {
        std::fs::write(dir.join(name), text).expect("write");
    }

    #[test]
    fn a_committed_folder_replaces_the_previous_output_whole() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let out = tmp.path().join("out");
        let first = StagedDir::new(&out, false, &[]).expect("stage");
        write(first.path(), "a.txt", "one");
        write(first.path(), "old_only.txt", "x");
        first.commit("test").expect("commit");
        let second = StagedDir::new(&out, false, &[]).expect("an ardet output is replaced");
        write(second.path(), "a.txt", "two");
        second.commit("test").expect("commit");
        assert_eq!(
            std::fs::read_to_string(out.join("a.txt")).expect("a"),
            "two"
        );
        assert!(
            !out.join("old_only.txt").exists(),
            "no file of the old output survives"
        );
        let left: Vec<_> = std::fs::read_dir(tmp.path()).expect("ls").collect();
        assert_eq!(left.len(), 1, "no staging folder is left behind");
    }

    #[test]
    fn a_failed_command_leaves_the_previous_output_untouched() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let out = tmp.path().join("out");
        let first = StagedDir::new(&out, false, &[]).expect("stage");
        write(first.path(), "a.txt", "one");
        first.commit("test").expect("commit");
        {
            let failed = StagedDir::new(&out, false, &[]).expect("stage");
            write(failed.path(), "a.txt", "half");
            // dropped without commit: the command failed
        }
        assert_eq!(
            std::fs::read_to_string(out.join("a.txt")).expect("a"),
            "one"
        );
        assert_eq!(std::fs::read_dir(tmp.path()).expect("ls").count(), 1);
    }

    #[test]
    fn a_foreign_folder_is_refused_without_force() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let out = tmp.path().join("mine");
        std::fs::create_dir(&out).expect("mkdir");
        write(&out, "thesis.tex", "precious");
        let err = StagedDir::new(&out, false, &[]).expect_err("refused");
        assert!(err.to_string().contains("--force"), "{err}");
        assert!(out.join("thesis.tex").exists());
        let forced = StagedDir::new(&out, true, &[]).expect("forced");
        forced.commit("test").expect("commit");
        assert!(!out.join("thesis.tex").exists());
    }

    #[test]
    fn the_output_may_not_hold_an_input() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let data = tmp.path().join("data");
        std::fs::create_dir_all(data.join("room_00")).expect("mkdir");
        write(&data, MARKER, "written by `ardet synth`\n");
        let err = StagedDir::new(&data, false, &[&data.join("room_00")]).expect_err("refused");
        assert!(err.to_string().contains("would replace the input"), "{err}");
        let err = StagedDir::new(&data, false, &[&data]).expect_err("refused");
        assert!(err.to_string().contains("would replace the input"), "{err}");
    }
}
