"""The examples are short scripts; each is run and its key result checked."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_sweep_wall_thickness(tmp_path):
    out = tmp_path / "sweep.png"
    env = {**os.environ, "PYTHONPATH": str(EXAMPLES.parent)}  # this checkout's sponge_fab
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / "sweep_wall_thickness.py"), str(out)],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    assert out.read_bytes()[:4] == b"\x89PNG" and "wrote" in res.stdout
    mod = runpy.run_path(str(EXAMPLES / "sweep_wall_thickness.py"))
    import numpy as np

    pcr, n = mod["sweep"](np.array([1.0, 1.5, 2.0]))
    assert np.all(np.diff(pcr) > 0)  # thicker walls buckle later
    assert n[1] == 2  # the published sample's lobe count


def test_custom_design(capsys):
    mod = runpy.run_path(str(EXAMPLES / "custom_design.py"))
    design = mod["checkerboard"]()
    assert design.h[0][:2] == (1.2, 2.0) and design.h[1][:2] == (2.0, 1.2)
    mod["main"]()
    out = capsys.readouterr().out
    assert "group 1: 5 cells" in out and "group 2: 4 cells" in out


def test_build_gripper(tmp_path, capsys):
    """The README's Python API example: load, vary, predict, build (no FE) from a Design object."""
    mod = runpy.run_path(str(EXAMPLES / "build_gripper.py"))
    result = mod["main"](str(tmp_path / "g"))
    out = capsys.readouterr().out
    assert "row 0: h = 1.4 mm" in out and "row 1: h = 2.5 mm" in out
    assert result.design.h[0][0] == 1.4 and result.fe is None
    assert result.report_path.is_file() and result.manifest_path.is_file()
    assert {c.h_mm for c in result.analytical} == {1.4, 2.5}
    assert "report.html" in result.files and "casting.md" in result.files
    assert result.manifest["design"]["h"][0][0] == 1.4


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_has_a_test(script):
    assert script.removesuffix(".py") in Path(__file__).read_text()
