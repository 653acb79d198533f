//! `ardet categories`: the COCO table.

use std::fmt::Write as _;
use std::io::Write as _;

use ardet::Category;

/// Options of `ardet categories`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON lines `{"index":…,"id":…,"name":…}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Prints the table (`index  id  name`, one category a line) or the JSON lines to stdout.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut s = String::from(if args.json { "" } else { "index  id  name\n" });
    for c in Category::all() {
        let (index, id, name) = (c.index(), c.coco_id(), c.name());
        if args.json {
            writeln!(s, r#"{{"index":{index},"id":{id},"name":"{name}"}}"#)?;
        } else {
            writeln!(s, "{index:>5}  {id:>2}  {name}")?;
        }
    }
    std::io::stdout().lock().write_all(s.as_bytes())?;
    Ok(())
}
