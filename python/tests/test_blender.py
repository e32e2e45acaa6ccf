"""The package inside Blender's own Python (bpy from PyPI, Python 3.11): the README's
recipe makes sun lamps pointing where the lights are."""

import os
import subprocess

import pytest

from conftest import ROOT, SUNRISE


def test_the_blender_recipe_makes_lamps_along_the_lights():
    python = os.environ.get("PROBECUT_BLENDER_PYTHON")
    required = os.environ.get("PROBECUT_EXTERNAL_TESTS") == "require"
    if not python:
        if required:
            pytest.fail("PROBECUT_BLENDER_PYTHON is required but not set (`.ci/run` sets it)")
        pytest.skip("no Blender Python (PROBECUT_BLENDER_PYTHON; `.ci/run` sets it)")
    p = subprocess.run(
        [python, str(ROOT / "python/tests/blender_lamps.py"), str(ROOT), SUNRISE],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "64 sun lamps" in p.stdout
