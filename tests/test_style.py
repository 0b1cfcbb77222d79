"""Ruff and mypy keep the style and the types, so nobody has to argue about them. CI (.ci/run)
also runs them directly; here they are part of the README's test command. A missing tool is a
failure, not a skip: both come with the test extra."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(list(cmd), cwd=ROOT, capture_output=True, text=True)


def test_ruff_is_installed():
    assert shutil.which("ruff") is not None, "ruff is missing: pip install -e '.[test]'"


def test_ruff_clean():
    res = _run("ruff", "check", str(ROOT))
    assert res.returncode == 0, res.stdout


def test_ruff_format_clean():
    res = _run("ruff", "format", "--check", str(ROOT))
    assert res.returncode == 0, res.stdout + res.stderr


def test_mypy_clean():
    res = _run(sys.executable, "-m", "mypy")
    assert "No module named mypy" not in res.stderr, "mypy is missing: pip install -e '.[test]'"
    assert res.returncode == 0, res.stdout + res.stderr
