//! The facade's examples compile and run to success.

use std::process::Command;

fn run_example(name: &str) {
    let workspace = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(workspace)
        .args(["run", "--quiet", "-p", "ardet", "--example", name])
        .output()
        .expect("cargo run starts");
    assert!(
        output.status.success(),
        "example {name} failed:\nstdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn custom_stage_example_runs() {
    run_example("custom_stage");
}
