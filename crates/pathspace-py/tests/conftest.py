"""Fixtures of the binding tests: the repository, the CLI they compare against, a scene."""

import os
import pathlib
import subprocess

import pytest

import pathspace

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENE = ROOT / "scenes" / "caustic-box.xml"
EDITS = ROOT / "docs" / "examples" / "caustic-box.edits.json"


def cli_path():
    """The CLI that `cargo test --workspace` builds (PATHSPACE_BIN overrides)."""
    if "PATHSPACE_BIN" in os.environ:
        return pathlib.Path(os.environ["PATHSPACE_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "debug" / "pathspace"


@pytest.fixture(scope="session")
def cli():
    """Run `pathspace ARGS...`; its stdout."""
    exe = cli_path()
    if not exe.is_file():
        pytest.fail(f"{exe}: no CLI to compare with (run `cargo test --workspace` or `cargo build --profile test` first)")

    def run(*args):
        done = subprocess.run([str(exe), *map(str, args), "--quiet"], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


@pytest.fixture(scope="session")
def scene():
    return pathspace.load(SCENE)
