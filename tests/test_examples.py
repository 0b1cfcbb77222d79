"""The examples are short scripts; each is run and its key result checked."""

from __future__ import annotations

import runpy
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_sweep_wall_thickness(tmp_path):
    out = tmp_path / "sweep.png"
    res = subprocess.run([sys.executable, str(EXAMPLES / "sweep_wall_thickness.py"), str(out)],
                         capture_output=True, text=True, check=True)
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


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_has_a_test(script):
    assert script.removesuffix(".py") in Path(__file__).read_text()
