//! Writes the shipped furniture meshes and their manifest (the same as
//! `ardet synth furniture --out fixtures/furniture`):
//!
//! `cargo run -p ardet-synth --example write_furniture -- fixtures/furniture`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).map_or_else(
        ardet_synth::furniture::fixture_dir,
        std::path::PathBuf::from,
    );
    for path in ardet_synth::furniture::write_fixtures(&dir)? {
        println!("{}", path.display());
    }
    Ok(())
}
