"""Sweeps on Dask and the fabrication-tolerance Monte Carlo: results equal direct calls, resume
recomputes nothing, failures are recorded, bad SPECs are refused before any work, and the
tolerance probabilities match a closed form."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from scipy.optimize import brentq, minimize_scalar
from scipy.stats import norm
from typer.testing import CliRunner

from sponge_fab.analytical import predict
from sponge_fab.analytical.shell import critical_pressure, critical_pressures
from sponge_fab.cli import app
from sponge_fab.design import design_from_dict, load_design
from sponge_fab.sweep import evaluate as ev
from sponge_fab.sweep import load_spec, run_sweep, spec_from_dict
from sponge_fab.sweep.sampling import make_points
from sponge_fab.sweep.tolerance import Tolerance, load_tolerances, tolerance_summary

ROOT = Path(__file__).resolve().parents[1]
GRIPPER = ROOT / "templates" / "gripper4x2.yaml"


def _spec_file(tmp: Path, body: dict) -> Path:
    path = tmp / "spec.yaml"
    path.write_text(yaml.safe_dump({"base": str(GRIPPER), **body}))
    return path


# -- a small sweep on a 2-process LocalCluster, shared by the tests below -------------------------
SMALL = {
    "vary": {"L": {"min": 28, "max": 44}, "h.rows[1]": [2.2, 2.6, 10.5]},  # 10.5 mm >= R: refused
    "sampling": {"method": "lhs", "n": 7, "seed": 4},
    "stages": ["analytical"],
}


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    spec = load_spec(_spec_file(tmp, SMALL))
    out = tmp / "out"
    first = run_sweep(spec, out, workers=2, plots=True)
    stamps = {f.name: f.stat().st_mtime_ns for f in (out / "points").glob("*.parquet")}
    resumed = run_sweep(spec, out, workers=2, resume=True, plots=False)
    return spec, out, first, stamps, resumed


def test_small_sweep_runs_on_two_worker_processes(small_sweep):
    spec, out, first, _, _ = small_sweep
    assert first.cluster is not None and first.cluster.local and first.cluster.workers == 2
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == 7 * 8  # one row per (point, cell)
    assert (out / "results.csv").read_text().count("\n") == 7 * 8 + 1
    assert len({r["worker"] for r in rows if r["status"] == "ok"}) >= 1
    names = {p.name for p in first.plots}
    assert {"pcr_n_vs_L.png", "pcr_n_vs_h_rows_1.png", "design_space.png"} <= names


def test_sweep_rows_equal_direct_predict_on_three_points(small_sweep):
    spec, out, _, _, _ = small_sweep
    rows = pq.read_table(out / "results.parquet").to_pylist()
    ok = sorted({r["point"] for r in rows if r["status"] == "ok"})
    assert len(ok) >= 3
    base = load_design(GRIPPER)
    for point in ok[:3]:
        mine = [r for r in rows if r["point"] == point]
        design = base.replace(
            actuation=None, L=mine[0]["var_L"], h={"rows": [base.h[0][0], mine[0]["var_h.rows[1]"]]}
        )
        direct = {(c.row, c.col): c for c in predict(design)}
        for r in mine:
            c = direct[(r["cell_row"], r["cell_col"])]
            assert r["analytical_pcr_kpa"] == pytest.approx(c.pcr_kpa, rel=1e-12)
            assert r["analytical_n"] == c.buckling.n and r["analytical_m"] == c.buckling.m
            assert r["h_mm"] == c.h_mm


def test_invalid_point_inside_the_ranges_is_recorded_not_fatal(small_sweep):
    _, out, first, _, _ = small_sweep
    rows = pq.read_table(out / "results.parquet").to_pylist()
    bad = [r for r in rows if r["status"] != "ok"]
    assert bad and all(r["status"] == "invalid" and r["var_h.rows[1]"] == 10.5 for r in bad)
    assert "thinner than the radius" in bad[0]["reason"]
    assert first.progress.failed == len({r["point"] for r in bad})
    assert first.progress.done == 7


def test_resumed_sweep_recomputes_nothing(small_sweep):
    _, out, first, stamps, resumed = small_sweep
    assert resumed.computed == () and resumed.progress.done == 0 and resumed.progress.skipped == 7
    assert resumed.cluster is None  # nothing to do: no cluster started
    assert {f.name: f.stat().st_mtime_ns for f in (out / "points").glob("*.parquet")} == stamps
    assert len(pq.read_table(out / "results.parquet")) == 7 * 8


def test_resume_runs_only_the_points_not_finished(tmp_path):
    spec = load_spec(_spec_file(tmp_path, {"vary": {"L": [30, 34, 38, 42]}}))
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, plots=False)
    victim = next((out / "points").glob("*.parquet"))
    lost = pq.read_table(victim).to_pylist()[0]["point_key"]
    victim.unlink()  # as if the sweep had been killed before this point was written
    again = run_sweep(spec, out, workers=1, resume=True, plots=False)
    assert again.computed == (lost,)
    assert len(pq.read_table(out / "results.parquet")) == 4 * 8


def test_failing_stage_is_recorded_with_its_reason(monkeypatch):
    spec = spec_from_dict({"base": yaml.safe_load(GRIPPER.read_text()), "vary": {"L": [30.0]}})
    _, points = make_points(spec)

    def broken(*_args):
        raise RuntimeError("solver exploded")

    monkeypatch.setitem(ev._STAGES, "analytical", broken)
    rows = ev.evaluate_batch(points, ("analytical",), None)
    assert len(rows) == 8 and {r["status"] for r in rows} == {"failed"}
    assert rows[0]["reason"] == "analytical: RuntimeError: solver exploded"


def test_point_key_is_the_design_not_the_order():
    data = yaml.safe_load(GRIPPER.read_text())
    a = make_points(spec_from_dict({"base": data, "vary": {"L": [30.0, 40.0]}}))[1]
    b = make_points(spec_from_dict({"base": data, "vary": {"L": [40.0, 30.0]}}))[1]
    assert a[0].key == b[1].key and a[0].key != a[1].key


@pytest.mark.parametrize(
    "body, message",
    [
        ({"vary": {"L": [30]}, "sampler": "grid"}, "unknown key 'sampler'"),
        ({"vary": {"L": [30]}, "stages": ["analytical", "buckle"]}, "unknown stage 'buckle'"),
        ({"vary": {"h": {"min": 11, "max": 14, "steps": 3}}}, "no sampled point is a valid design"),
        ({"vary": {"Q": [1]}}, "cannot vary 'Q'"),
        ({"vary": {"L": {"min": 30, "max": 40}}}, "needs 'steps' for grid"),
    ],
)
def test_bad_spec_exits_2_before_any_work(tmp_path, body, message):
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["sweep", str(_spec_file(tmp_path, body)), "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert message in res.output and "Traceback" not in res.output
    assert not out.exists()


def test_foreign_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    res = CliRunner().invoke(app, ["sweep", str(_spec_file(tmp_path, {"vary": {"L": [30]}})), "-o", str(out)])
    assert res.exit_code == 2 and "not an earlier sweep output" in res.output
    assert (out / "mine.txt").read_text() == "keep"


@pytest.mark.parametrize("damage", ["a file of yours", "an edited results.csv"])
def test_a_fresh_sweep_keeps_what_is_not_the_sweeps(damage, tmp_path):
    """Issue 40 (the output rule, everywhere): a fresh start on an earlier sweep output deleted
    the sweep's own file names whatever they held, and wrote beside a user's files. Now a file
    that is not a sweep's, or a result edited since (sweep.json lists them with their SHA-256),
    is refused before any work; --resume still adds to the folder and deletes nothing."""
    from sponge_fab.errors import DesignError

    spec = load_spec(_spec_file(tmp_path, {"vary": {"L": [30, 34]}}))
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, plots=False)
    assert set(json.loads((out / "sweep.json").read_text())["files"]) == {"results.csv", "results.parquet"}
    run_sweep(spec, out, workers=1, plots=False)  # an untouched earlier output is replaced
    if damage == "a file of yours":
        (out / "notes.txt").write_text("mine")
        words = "holds 'notes.txt', which a sweep does not write"
    else:
        (out / "results.csv").write_text("my edits")
        words = "'results.csv' was changed since the sweep wrote it"
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    with pytest.raises(DesignError, match=words):
        run_sweep(spec, out, workers=1, plots=False)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    res = CliRunner().invoke(
        app, ["sweep", str(_spec_file(tmp_path, {"vary": {"L": [30, 34]}})), "-o", str(out)]
    )
    assert res.exit_code == 2 and words in res.stderr and len(res.stderr.strip().splitlines()) == 1
    run_sweep(spec, out, workers=1, plots=False, resume=True)
    assert (out / "notes.txt").exists() or damage != "a file of yours"


# -- the vectorised analytical model -------------------------------------------------------------
@pytest.mark.parametrize("model", ["donnell", "sanders"])
def test_critical_pressures_equals_critical_pressure(model):
    rng = np.random.default_rng(2)
    R, L, h = 10 + rng.normal(0, 1, 40), 35 + rng.normal(0, 8, 40), 1.5 + rng.normal(0, 0.4, 40)
    p, n, m = critical_pressures(R, L, h, 30.0, 0.234, 0.49995, model)
    for k in range(40):
        ref = critical_pressure(float(R[k]), float(L[k]), float(h[k]), 30.0, 0.234, 0.49995, model)
        assert p[k] == pytest.approx(ref.pcr_mpa, rel=1e-12) and (n[k], m[k]) == (ref.n, ref.m)


# -- tolerance ------------------------------------------------------------------------------------
def test_profiles_state_every_tolerance_and_its_source():
    for process in ("fdm-0.4", "resin"):
        tol = load_tolerances(process)
        assert set(tol) == {"h", "R", "L", "t", "E"}
        assert all(t.sd > 0 and len(t.source) > 20 for t in tol.values())
        assert all("assumption" in t.source for t in tol.values())  # said honestly


def test_window_probability_matches_closed_form_for_normal_h():
    """Two cells, only h varies (normal, sd s): pcr(h) is monotone, so
    P(open at x) = Phi((h*(x) - h1)/s) * (1 - Phi((h*(x) - h2)/s)) with h* = pcr^-1(x)."""
    design = design_from_dict(
        {
            "name": "pair",
            "material": "elite-double-8",
            "rows": 1,
            "cols": 2,
            "d": 30,
            "R": 10,
            "L": 35,
            "t": 3,
            "a": 3,
            "h": {"cols": [1.5, 1.62]},
        }
    )
    s, n = 0.1, 5000
    zero = {k: Tolerance(k, 0.0, "mm", "part", "test") for k in ("R", "L", "t")}
    tol = {
        **zero,
        "h": Tolerance("h", s, "mm", "cell", "test"),
        "E": Tolerance("E", 0.0, "fraction", "batch", "test"),
    }
    res = tolerance_summary(design, samples=n, seed=7, tolerances=tol)
    mat = design.material

    def pcr_kpa(h: float) -> float:
        return critical_pressure(10.0, 35.0, h, 30.0, mat.E_mpa, mat.nu, design.model).pcr_kpa

    def h_of(x: float) -> float:
        return brentq(lambda h: pcr_kpa(h) - x, 0.5, 3.0, xtol=1e-12)

    def exact(x: float) -> float:
        hx = h_of(x)
        return norm.cdf((hx - 1.5) / s) * (1.0 - norm.cdf((hx - 1.62) / s))

    (w,) = res.windows
    p_exact = exact(w.setpoint_kpa)
    se = math.sqrt(p_exact * (1 - p_exact) / n)
    assert 0.2 < p_exact < 0.8  # a case where the window really is uncertain
    assert abs(w.p_open - p_exact) < 4 * se
    best = minimize_scalar(lambda x: -exact(x), bounds=(pcr_kpa(1.45), pcr_kpa(1.7)), method="bounded")
    assert abs(w.p_open - (-best.fun)) < 4 * se + 0.002  # the set-point found is the best one
    c0 = res.cells[0]
    for q, got in ((0.05, c0.p05_kpa), (0.5, c0.p50_kpa), (0.95, c0.p95_kpa)):
        assert got == pytest.approx(pcr_kpa(1.5 + s * norm.ppf(q)), rel=0.01)


def test_tolerance_json_has_the_documented_keys():
    res = CliRunner().invoke(app, ["tolerance", str(GRIPPER), "--samples", "400", "--json", "--seed", "3"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert {"design", "samples", "cells", "windows"} <= set(data)
    assert set(data["cells"][0]) >= {"row", "col", "pcr_kpa"}
    assert set(data["cells"][0]["pcr_kpa"]) == {"p05", "p50", "p95"}
    (w,) = data["windows"]
    assert {"lower_group", "upper_group", "p_open", "setpoint_kpa"} <= set(w)
    assert 0.93 < w["setpoint_kpa"] < 3.39  # between the two rows' nominal pcr
    assert "<section id='tolerance'>" in tolerance_summary(load_design(GRIPPER), 200, 1).html_fragment()


def test_tolerance_unknown_process_exits_2():
    res = CliRunner().invoke(app, ["tolerance", str(GRIPPER), "--process", "cnc"])
    assert res.exit_code == 2 and "unknown process profile" in res.output


# -- FE through the sweep (slow) -----------------------------------------------------------------
@pytest.mark.slow
def test_fe_sweep_equals_direct_fe_on_three_points(tmp_path):
    from sponge_fab.solve import analyse

    fluidic = ROOT / "templates" / "fluidic2x1.yaml"
    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(
        yaml.safe_dump(
            {
                "base": str(fluidic),
                "vary": {"L": [40.0, 44.0, 48.0]},
                "stages": ["analytical", {"fe": {"fidelity": "coarse"}}],
            }
        )
    )
    out = tmp_path / "out"
    run_sweep(load_spec(spec_path), out, workers=2, plots=False)
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert {r["status"] for r in rows} == {"ok"}
    base = load_design(fluidic)
    for L in (40.0, 44.0, 48.0):
        direct, _ = analyse(base.replace(actuation=None, L=L), fidelity="coarse", mesh_check="off")
        for c in direct.cells:
            (r,) = [r for r in rows if r["var_L"] == L and (r["cell_row"], r["cell_col"]) == (c.row, c.col)]
            assert r["fe_pcr_kpa"] == pytest.approx(c.pcr_kpa, rel=1e-6)
            assert r["fe_n"] == c.n and r["fe_pattern"] == direct.pattern


def test_missing_dask_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "distributed", None)
    res = CliRunner().invoke(
        app, ["sweep", str(_spec_file(tmp_path, {"vary": {"L": [30]}})), "-o", str(tmp_path / "out")]
    )
    assert res.exit_code == 2 and "pip install 'sponge-fab[sweep]'" in res.output
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_molds_check_stage_matches_the_casting_checks():
    from sponge_fab.casting import build_molds, run_all

    fluidic = ROOT / "templates" / "fluidic2x1.yaml"
    spec = spec_from_dict(
        {"base": yaml.safe_load(fluidic.read_text()), "vary": {"L": [44.0]}, "stages": ["molds-check"]}
    )
    _, points = make_points(spec)
    rows = ev.evaluate_batch(points, spec.stages, None)
    design = load_design(fluidic).replace(actuation=None)
    checks = run_all(design, build_molds(design))
    expected = (
        "fail"
        if any(c.status == "fail" for c in checks)
        else ("warn" if any(c.status == "warn" for c in checks) else "pass")
    )
    assert {r["molds_status"] for r in rows} == {expected} and rows[0]["status"] == "ok"


# -- the nonlinear stage -------------------------------------------------------------------------
def test_nonlinear_stage_options_are_parsed_and_keyed():
    base = yaml.safe_load(GRIPPER.read_text())
    plain = spec_from_dict({"base": base, "vary": {"L": [30]}, "stages": ["analytical", {"fe": None}]})
    nl = spec_from_dict(
        {
            "base": base,
            "vary": {"L": [30]},
            "stages": [{"nonlinear": {"periodic": True, "imperfection": 0.05}}],
        }
    )
    assert nl.options == {
        "fidelity": None,
        "nonlinear": {"fidelity": "coarse", "periodic": True, "imperfection": 0.05},
    }
    assert plain.options == {"fidelity": "coarse", "nonlinear": None}
    # sweeps without the nonlinear stage keep the keys they had (a --resume still finds them)
    _, (p,) = make_points(plain)
    old = json.dumps({"design": p.raw, "stages": ["analytical", "fe"], "fidelity": "coarse"}, sort_keys=True)
    assert p.key == __import__("hashlib").sha256(old.encode()).hexdigest()[:16]
    # the nonlinear options are part of what a point computes, so they change its key
    other = spec_from_dict(
        {
            "base": base,
            "vary": {"L": [30]},
            "stages": [{"nonlinear": {"periodic": True, "imperfection": 0.01}}],
        }
    )
    assert make_points(nl)[1][0].key != make_points(other)[1][0].key


@pytest.mark.parametrize(
    ("stages", "words"),
    [
        ([{"nonlinear": {"periodic": "maybe"}}], "periodic"),
        ([{"nonlinear": {"imperfection": -0.1}}], "imperfection"),
        ([{"nonlinear": {"fidelity": "ultra"}}], "fidelity"),
        ([{"nonlinear": {"steps": 3}}], "steps"),
        ([{"molds-check": {"bed": 1}}], "takes no options"),
    ],
)
def test_bad_nonlinear_stage_options_exit_2(tmp_path, stages, words):
    spec = _spec_file(tmp_path, {"vary": {"L": [30]}, "stages": stages})
    res = CliRunner().invoke(app, ["sweep", str(spec), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2 and words in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


def test_periodic_nonlinear_stage_refuses_several_wall_thicknesses():
    """gripper4x2 has two wall thicknesses; the periodic cell has one: a failed point, with why."""
    spec = spec_from_dict(
        {
            "base": yaml.safe_load(GRIPPER.read_text()),
            "vary": {"L": [30]},
            "stages": [{"nonlinear": {"periodic": True}}],
        }
    )
    _, points = make_points(spec)
    rows = ev.evaluate_batch(points, spec.stages, spec.options)
    assert {r["status"] for r in rows} == {"failed"}
    assert "one wall thickness" in rows[0]["reason"] and rows[0]["nl_pcr_kpa"] is None


@pytest.mark.slow
def test_nonlinear_sweep_equals_direct_inflate(tmp_path):
    """Two short periodic cells (L = 11, 12 mm) through the sweep on two workers; the L = 12 point
    equals a direct inflate, and the shorter cell buckles later (stiffer)."""
    from sponge_fab.solve.inflate import inflate

    paper = ROOT / "templates" / "paper_L36.yaml"
    spec_path = tmp_path / "spec.yaml"
    opts = {"fidelity": "coarse", "periodic": True, "imperfection": 0.01}
    spec_path.write_text(
        yaml.safe_dump(
            {"base": str(paper), "vary": {"L": [11.0, 12.0]}, "stages": ["analytical", {"nonlinear": opts}]}
        )
    )
    out = tmp_path / "out"
    run_sweep(load_spec(spec_path), out, workers=2, plots=True)
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert {r["status"] for r in rows} == {"ok"}, {r["reason"] for r in rows}
    by_L = {L: [r for r in rows if r["var_L"] == L] for L in (11.0, 12.0)}
    direct = inflate(load_design(paper).replace(L=12.0), periodic=True, imperfection_h=0.01, stop_at_pcr=True)
    assert direct.pcr_kpa is not None
    for r in by_L[12.0]:
        assert r["nl_pcr_kpa"] == pytest.approx(direct.pcr_kpa, rel=1e-6)
        assert r["nl_pattern"] == direct.pattern and r["nl_pcr_rule"] == direct.pcr.rule
        cell = next(c for c in direct.cells if (c.row, c.col) == (r["cell_row"] % 2, r["cell_col"] % 2))
        assert r["nl_n"] == cell.n
        assert r["nl_dofs"] == direct.dofs and r["time_nonlinear_s"] > 0
    assert by_L[11.0][0]["nl_pcr_kpa"] > by_L[12.0][0]["nl_pcr_kpa"]
    assert (out / "plots" / "pcr_n_vs_L.png").stat().st_size > 0
