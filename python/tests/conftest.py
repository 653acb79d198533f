"""Shared fixtures: where the repository, ../shared and the `ardet` binary are.

Data a test needs and cannot find is a failure, never a skip."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared"


def require(path: pathlib.Path) -> pathlib.Path:
    if not path.exists():
        pytest.fail(f"test data missing: {path} (../shared must lie beside the checkout)")
    return path


@pytest.fixture(scope="session")
def shared() -> pathlib.Path:
    return require(SHARED)


@pytest.fixture(scope="session")
def ardet_bin() -> pathlib.Path:
    """The CLI, for cross-checks: $ARDET_BIN, else target/debug/ardet (built by cargo)."""
    path = pathlib.Path(os.environ.get("ARDET_BIN", REPO / "target" / "debug" / "ardet"))
    if not path.exists():
        pytest.fail(f"{path} not found: build it with `cargo build -p ardet-cli` or set ARDET_BIN")
    return path


def run_cli(ardet_bin: pathlib.Path, *args: str) -> str:
    done = subprocess.run([str(ardet_bin), *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def cli_error(ardet_bin: pathlib.Path, *args: str) -> str:
    """The message the CLI prints for a failing command (`error: MESSAGE`)."""
    done = subprocess.run([str(ardet_bin), *args], capture_output=True, text=True)
    assert done.returncode == 1, (done.stdout, done.stderr)
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), done.stderr
    return line[len("error: "):]
