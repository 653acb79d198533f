//! One module per subcommand.

pub mod ablation;
pub mod categories;
pub mod detect;
pub mod eval;
pub mod import;
pub mod merge;
pub mod objects;
pub mod replay;
pub mod soak;
pub mod study;
pub mod sweep;
pub mod synth;

/// `--rerun FILE.rrd` of synth, ablation, replay and detect ([`ardet_experiment::rerun_log`]).
#[derive(Debug, clap::Args)]
pub struct RerunArgs {
    /// Also log every frame to a rerun recording (view with `rerun FILE.rrd`, rerun-sdk
    /// 0.36.3), written whole once the command succeeded; needs `--features rerun`.
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<std::path::PathBuf>,
}

impl RerunArgs {
    /// Checks the path and starts the recording, before any work.
    pub fn open(&self) -> anyhow::Result<Option<ardet_experiment::rerun_log::Recorder>> {
        let line: Vec<String> = std::env::args_os()
            .map(|a| a.to_string_lossy().into())
            .collect();
        ardet_experiment::rerun_log::Recorder::open(self.rerun.as_deref(), &line)
    }
}

/// Writes the recording into place, last, and says so.
pub fn finish_rerun(r: Option<ardet_experiment::rerun_log::Recorder>) -> anyhow::Result<()> {
    if let Some(path) = ardet_experiment::rerun_log::Recorder::close(r)? {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `--threads N`: `1..=ardet_core::limits::MAX_THREADS` (more only slows down: issue 16 found
/// `detect --threads 1000` taking minutes).
pub fn parse_threads(s: &str) -> Result<usize, String> {
    parse_count(s, "a thread count", ardet_core::limits::MAX_THREADS, "")
}

/// `--rooms N` / `--sessions N` / `--seeds N`: `1..=ardet_core::limits::MAX_SESSIONS`.
pub fn parse_sessions(s: &str) -> Result<usize, String> {
    let max = ardet_core::limits::MAX_SESSIONS;
    parse_count(
        s,
        "a number of sessions",
        max,
        " (ardet_core::limits::MAX_SESSIONS)",
    )
}

/// A count in `1..=max`; errors say what it counts and the bound.
fn parse_count(s: &str, what: &str, max: usize, bound: &str) -> Result<usize, String> {
    let n: usize = s.parse().map_err(|e| format!("{s:?} is not {what}: {e}"))?;
    if n == 0 || n > max {
        return Err(format!("{n}: must lie in 1..={max}{bound}"));
    }
    Ok(n)
}

/// `WxH` (or `WXH`) with both sides at least `min` pixels, e.g. `640x480`.
pub fn parse_wxh(s: &str, min: u32) -> Result<(u32, u32), String> {
    let parsed = s
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if w >= min && h >= min => Ok((w, h)),
        _ => Err(format!(
            "expected WIDTHxHEIGHT with both sides ≥ {min}, e.g. 640x480, got {s:?}"
        )),
    }
}

/// Swaps the staged output into place and says what was written (paths under `--out`).
pub fn commit_and_report(
    staged: ardet_experiment::output::StagedDir,
    command: &str,
    wrote: &[std::path::PathBuf],
) -> anyhow::Result<()> {
    let names: Vec<String> = wrote
        .iter()
        .map(|p| {
            staged
                .final_name(&staged.path().join(p))
                .display()
                .to_string()
        })
        .collect();
    staged.commit(command)?;
    if !names.is_empty() {
        eprintln!("wrote {}", names.join(", "));
    }
    Ok(())
}
