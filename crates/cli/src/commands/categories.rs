//! `ardet categories`: the COCO table.

use std::io::Write;

use ardet::Category;

/// Options of `ardet categories`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON lines `{"index":…,"id":…,"name":…}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Prints the table to stdout.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    write!(out, "{}", render(args.json))?;
    Ok(())
}

fn render(json: bool) -> String {
    let mut s = String::new();
    if !json {
        s.push_str("index  id  name\n");
    }
    for c in Category::all() {
        if json {
            s.push_str(&format!(
                "{{\"index\":{},\"id\":{},\"name\":\"{}\"}}\n",
                c.index(),
                c.coco_id(),
                c.name()
            ));
        } else {
            s.push_str(&format!(
                "{:>5}  {:>2}  {}\n",
                c.index(),
                c.coco_id(),
                c.name()
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lists_all_80_with_official_ids() {
        let table = render(false);
        assert_eq!(table.lines().count(), 81);
        assert!(table.contains("   56  62  chair\n"));
        assert!(table.contains("   79  90  toothbrush\n"));
        let json = render(true);
        assert!(
            json.lines()
                .any(|l| l == r#"{"index":60,"id":67,"name":"dining table"}"#)
        );
    }
}
