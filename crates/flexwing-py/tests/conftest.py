"""Shared helpers of the Python tests: the command-line binary built by `cargo test --release`
(or `cargo build --release`), run on the same deck as the Python call."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def cli_binary():
    """The flexwing binary: $FLEXWING_CLI, or the workspace's target/release/flexwing."""
    path = pathlib.Path(os.environ.get("FLEXWING_CLI", ROOT / "target" / "release" / "flexwing"))
    if not path.is_file():
        raise AssertionError(
            f"{path} not found: build it with `cargo build --release` (the tests compare the "
            "Python results with the command line's)"
        )
    return path


def run_cli(*args, tmp_path):
    """Run `flexwing ARGS --json --out TMP`; returns (exit code, JSON or None, stderr)."""
    out = subprocess.run(
        [str(cli_binary()), *args, "--json", "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        check=False,
    )
    data = json.loads(out.stdout) if out.stdout.strip() else None
    if data is not None:
        data.pop("output_folder", None)
    return out.returncode, data, out.stderr


@pytest.fixture
def cli(tmp_path):
    return lambda *args: run_cli(*args, tmp_path=tmp_path)
