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


@pytest.mark.parametrize("script", sorted(p.name for p in [*EXAMPLES.glob("*.py"), *EXAMPLES.glob("*.yaml")]))
def test_every_example_has_a_test(script):
    assert script.removesuffix(".py").removesuffix(".yaml") in Path(__file__).read_text()


# -- the example SPECs of `sponge-fab sweep` (issue 39, 4: both documented SPECs failed) ---------

DOCS = [EXAMPLES.parent / "README.md", *sorted((EXAMPLES.parent / "docs").glob("*.md"))]


def _shown_specs() -> dict[str, list[str]]:
    """Every YAML block of the docs that starts with ``# examples/NAME.yaml``: NAME -> the blocks."""
    import re

    shown: dict[str, list[str]] = {}
    for doc in DOCS:
        for body in re.findall(r"```yaml\n(.*?)```", doc.read_text(), flags=re.S):
            first = body.splitlines()[0]
            m = re.match(r"# examples/([\w.-]+\.yaml)", first)
            if m:
                shown.setdefault(m.group(1), []).append(body)
    return shown


def test_the_docs_show_the_example_specs_as_they_are():
    """The docs include the example files verbatim (a test, not a copy by hand), and every
    example SPEC is shown somewhere."""
    shown = _shown_specs()
    specs = sorted(p.name for p in EXAMPLES.glob("sweep_*.yaml"))
    assert specs and sorted(shown) == specs
    for name, blocks in shown.items():
        assert all(b == (EXAMPLES / name).read_text() for b in blocks), name


def _run_spec(name: str, tmp_path: Path):
    from sponge_fab.sweep import load_spec, run_sweep

    return run_sweep(load_spec(EXAMPLES / name), tmp_path / "out", workers=2, plots=False)


@pytest.mark.parametrize("name", ["sweep_L_and_h.yaml", "sweep_lhs_E.yaml"])
def test_sweep_spec_examples_run(name, tmp_path):
    import pyarrow.parquet as pq

    result = _run_spec(name, tmp_path)
    rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    points = {"sweep_L_and_h.yaml": 6, "sweep_lhs_E.yaml": 200}[name]
    assert result.progress.done == points and result.progress.failed == 0
    assert len(rows) == points * 8 and all(r["status"] == "ok" and r["analytical_pcr_kpa"] > 0 for r in rows)
    if name == "sweep_L_and_h.yaml":
        assert {r["molds_status"] for r in rows} <= {"pass", "warn"}


@pytest.mark.slow
@pytest.mark.soak  # 8 FE solves at coarse, about 4 min: `pytest -m soak` (tests/test_fe.py holds L = 46)
def test_the_gripper_L_sweep_covers_every_cell_with_fe(tmp_path, report):
    """Issue 39 (5): the gripper's L from 25 to 46 mm at coarse FE: every point, every cell has
    an FE pcr."""
    import pyarrow.parquet as pq

    result = _run_spec("sweep_L_fe.yaml", tmp_path)
    rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    missing = [
        (r["L_mm"], r["cell_row"], r["cell_col"], r["reason"]) for r in rows if r["fe_pcr_kpa"] is None
    ]
    report(f"gripper L sweep 25-46 mm, coarse FE: {len(rows)} cells, {len(missing)} without an FE pcr")
    assert result.progress.failed == 0 and missing == []
