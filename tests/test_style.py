"""Ruff keeps the style, so nobody has to argue about it."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff comes with the test extra")
def test_ruff_clean():
    res = subprocess.run(["ruff", "check", str(ROOT)], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout
