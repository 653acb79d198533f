//! `include/ardet.h` is what cbindgen makes of this crate today: the test fails when the
//! committed header is stale. `ARDET_BLESS=1 cargo test -p ardet-ffi --test header` rewrites it.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = dir.join("include/ardet.h");
    if std::env::var_os("ARDET_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write include/ardet.h");
        return;
    }
    let committed = std::fs::read(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (regenerate it with ARDET_BLESS=1)", path.display()));
    assert!(
        committed == generated,
        "{} is stale: regenerate it with `ARDET_BLESS=1 cargo test -p ardet-ffi --test header` \
         and commit it",
        path.display()
    );
}
