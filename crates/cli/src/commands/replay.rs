//! `ardet replay`: a JSON-lines stream of detections through the scale test and the semantic
//! map, every factor printed (the stream format: [`ardet_experiment::replay`]).

use std::io::BufWriter;
use std::path::PathBuf;

use anyhow::Context;
use ardet_experiment::replay::replay_logged as replay;
use ardet_scale::ScaleDb;

/// Options of `ardet replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scale database (TOML, docs/spec.md §5.2) replacing the shipped one.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// JSON-lines input; `-` or nothing reads standard input.
    #[arg(value_name = "FILE|-")]
    pub input: Option<PathBuf>,
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Runs the command: reads the stream, prints one line per detection to stdout.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let db = match &args.scale_db {
        Some(path) => ScaleDb::from_toml_file(path)?,
        None => ScaleDb::shipped(),
    };
    let rec = args.rerun.open()?;
    let stdout = std::io::stdout();
    let out = BufWriter::new(stdout.lock());
    let (stdin, r) = (std::io::stdin(), rec.as_ref());
    match args.input.as_deref() {
        None => replay(stdin.lock(), out, &db, "<stdin>", r)?,
        Some(p) if p.as_os_str() == "-" => replay(stdin.lock(), out, &db, "<stdin>", r)?,
        Some(path) => {
            let file = std::fs::File::open(path)
                .with_context(|| format!("cannot open {}", path.display()))?;
            replay(
                std::io::BufReader::new(file),
                out,
                &db,
                &path.display().to_string(),
                r,
            )?
        }
    }
    super::finish_rerun(rec)
}
