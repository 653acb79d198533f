//! `ardet-core` must never pull heavy or native dependencies (STYLE: keep them out of the core).

use std::process::Command;

#[test]
fn core_never_pulls_heavy_dependencies() {
    let workspace = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(workspace)
        .args([
            "tree",
            "-p",
            "ardet-core",
            "--all-features",
            "-e",
            "normal,build",
            "--prefix",
            "none",
            "--offline",
        ])
        .output()
        .expect("cargo tree runs");
    assert!(
        output.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let tree = String::from_utf8(output.stdout).expect("utf-8");
    let crates: Vec<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(
        crates.contains(&"nalgebra"),
        "the tree looks wrong:\n{tree}"
    );
    for banned in [
        "ort",
        "ort-sys",
        "rapier3d",
        "parry3d",
        "image",
        "tobj",
        "criterion",
    ] {
        assert!(
            !crates.contains(&banned),
            "ardet-core pulls {banned}:\n{tree}"
        );
    }
    let direct = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(workspace)
        .args([
            "tree",
            "-p",
            "ardet-core",
            "--all-features",
            "-e",
            "normal",
            "--depth",
            "1",
            "--prefix",
            "none",
            "--offline",
        ])
        .output()
        .expect("cargo tree runs");
    let direct = String::from_utf8(direct.stdout).expect("utf-8");
    let names: Vec<&str> = direct
        .lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for name in &names {
        assert!(
            ["nalgebra", "thiserror", "serde"].contains(name),
            "unexpected direct dependency {name} of ardet-core"
        );
    }
}
