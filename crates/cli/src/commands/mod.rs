//! One module per subcommand.

pub mod ablation;
pub mod categories;
pub mod detect;
pub mod eval;
pub mod import;
pub mod merge;
pub mod replay;
pub mod study;
pub mod sweep;
pub mod synth;

/// `--threads N`: `1..=ardet_core::limits::MAX_THREADS` (more only slows down: issue 16 found
/// `detect --threads 1000` taking minutes).
pub fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|e| format!("{s:?} is not a thread count: {e}"))?;
    ardet_core::limits::check_threads("--threads", n)
        .map_err(|_| format!("{n}: must lie in 1..={}", ardet_core::limits::MAX_THREADS))
}

/// `--rooms N` / `--sessions N`: `1..=ardet_core::limits::MAX_SESSIONS`.
pub fn parse_sessions(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|e| format!("{s:?} is not a number of sessions: {e}"))?;
    if n == 0 || n > ardet_core::limits::MAX_SESSIONS {
        return Err(format!(
            "{n}: must lie in 1..={} (ardet_core::limits::MAX_SESSIONS)",
            ardet_core::limits::MAX_SESSIONS
        ));
    }
    Ok(n)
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
