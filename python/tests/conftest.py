"""Shared fixtures: the repository's root, its shipped frames, and the command line."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUN = str(ROOT / "sequences/sun/sun.####.exr")
SUNRISE = str(ROOT / "sequences/probes/sunrise.exr")
COURTYARD = str(ROOT / "sequences/probes/courtyard.exr")


def probecut_bin():
    """The command line to compare with: PROBECUT_BIN (tests/python.rs sets it), else the
    release build."""
    path = os.environ.get("PROBECUT_BIN") or str(ROOT / "target/release/probecut")
    if not os.path.exists(path):
        pytest.fail(f"no probecut binary at {path}: run `cargo build --release` or set PROBECUT_BIN")
    return path


def run_cli(*args, codes=(0,)):
    """Runs `probecut ARGS` and returns its stdout (bytes); fails the test on an exit code
    not in `codes` (1: some frames failed or were missing)."""
    p = subprocess.run([probecut_bin(), *args], capture_output=True, cwd=ROOT)
    assert p.returncode in codes, p.stderr.decode()
    return p.stdout


def cli_json(*args):
    return json.loads(run_cli(*args))


@pytest.fixture(scope="session")
def sunrise():
    import probecut

    return probecut.read_frame(SUNRISE)
