"""Planners: inverse design of h / L, pressure windows with the model margin, mixing schedules."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from functools import partial

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from sponge_fab.analytical import MODELS, critical_pressure, predict
from sponge_fab.design import design_from_dict, load_design, material_cards
from sponge_fab.errors import DesignError, StageError
from sponge_fab.planning import model_margin, pressure_windows
from sponge_fab.planning.fe_check import fe_corrected, solve_fe_pcr
from sponge_fab.planning.inverse import inverse_h, inverse_L, parse_targets
from sponge_fab.planning.schedule import concentration, max_ratio, mixing_schedule, time_ratio
from sponge_fab.planning.windows import MIN_WINDOW_REL

MAT = material_cards()["elite-double-8"]
BASE = {
    "name": "t",
    "material": "elite-double-8",
    "rows": 2,
    "cols": 2,
    "d": 30,
    "R": 10,
    "L": 36,
    "t": 3,
    "a": 3,
    "h": 1.5,
}


def make(**over):
    return design_from_dict({**BASE, **over})


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "sponge_fab", *map(str, args)], capture_output=True, text=True
    )


def assert_one_line_error(res, code):
    assert res.returncode == code, res.stderr
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), res.stderr
    return lines[0]


# -- the monotonicity the root finder relies on -----------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_pcr_monotone_in_h_and_L(model):
    hs = np.linspace(0.6, 3.0, 60)
    Ls = np.linspace(10 / 0.6, 10 / 0.1, 60)
    for L in (20.0, 35.0, 60.0, 100.0):
        p = [critical_pressure(10, L, h, 30, MAT.E_mpa, MAT.nu, model).pcr_mpa for h in hs]
        assert np.all(np.diff(p) > 0), (model, L)
    for h in (0.6, 1.5, 3.0):
        p = [critical_pressure(10, L, h, 30, MAT.E_mpa, MAT.nu, model).pcr_mpa for L in Ls]
        assert np.all(np.diff(p) < 0), (model, h)


# -- inverse design -----------------------------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("h", [[[1.2, 1.5], [2.0, 2.9]], [[1.0, 3.0], [1.7, 2.2]]])
def test_round_trip_predict_inverse_same_h(h, model):
    design = make(h=h, model=model, L=30)
    pcr = [[c.pcr_kpa for c in predict(design)][i * 2 : (i + 1) * 2] for i in range(2)]
    solved = inverse_h(design, parse_targets(pcr, design)).design
    for i in range(2):
        for j in range(2):
            assert solved.h[i][j] == pytest.approx(h[i][j], rel=0.01)
            assert solved.h[i][j] == pytest.approx(h[i][j], abs=2e-4)  # much better than 1 %


@settings(max_examples=40, deadline=None)
@given(h=st.floats(1.0, 3.0), L=st.floats(17.0, 100.0), model=st.sampled_from(MODELS))
def test_round_trip_any_printable_wall(h, L, model):
    design = make(h=h, L=L, model=model)
    solved = inverse_h(design, parse_targets(predict(design)[0].pcr_kpa, design)).design
    assert solved.h[1][1] == pytest.approx(h, rel=1e-3)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("h", [1.0, 1.0000000000000002, 2.9999999999999996, 3.0])
def test_round_trip_at_the_edges_of_the_wall_range(h, model):
    """A design at the thinnest (thickest) printable wall: its own pcr as the target is in reach,
    though recomputed at the range's end it differs in the last digits (hypothesis found
    h = 1.0000000000000002, L = 17 refused as out of reach)."""
    design = make(h=h, L=17.0, model=model)
    solved = inverse_h(design, parse_targets(predict(design)[0].pcr_kpa, design)).design
    assert solved.h[1][1] == pytest.approx(h, rel=1e-9)


def test_published_gripper_targets_give_the_rows(templates, published, report):
    """Targets 0.94 / 3.71 kPa on the template (L = 35 mm, the paper gives no L) -> h near 1.5 / 2.5."""
    design = load_design(templates / "gripper4x2.yaml")
    assert design.L == 35
    rows = published["gripper_4x2"]["rows"]
    targets = parse_targets({"rows": [r["pcr_analytical"] for r in rows]}, design)
    res = inverse_h(design, targets)
    h0, h1 = res.design.h[0][0], res.design.h[1][0]
    assert all(v == h0 for v in res.design.h[0]) and all(v == h1 for v in res.design.h[1])
    assert h0 < h1  # the low-pressure row is the thin one
    assert h0 == pytest.approx(rows[0]["h"], rel=0.05)
    assert h1 == pytest.approx(rows[1]["h"], rel=0.05)
    for g in targets.groups:
        assert res.achieved_kpa[g.label] == pytest.approx(g.pcr_kpa, rel=1e-3)
    report(
        f"inverse gripper (L = 35 mm, donnell): 0.94 / 3.71 kPa -> h = {h0:.3f} / {h1:.3f} mm "
        f"(published 1.5 / 2.5 mm: {100 * (h0 / 1.5 - 1):+.1f} % / {100 * (h1 / 2.5 - 1):+.1f} %)"
    )


def test_targets_per_column_and_all():
    design = make()
    by_col = inverse_h(design, parse_targets("{cols: [0.6, 1.2]}", design)).design
    assert by_col.h[0] == by_col.h[1] and by_col.h[0][0] < by_col.h[0][1]
    one = inverse_h(design, parse_targets("900 Pa", design)).design
    assert len({v for row in one.h for v in row}) == 1
    assert predict(one)[0].pcr_kpa == pytest.approx(0.9, rel=1e-3)


@pytest.mark.parametrize(
    ("process", "target", "edge_h"), [("fdm-0.4", 40.0, 3.0), ("fdm-0.4", 0.1, 1.0), ("resin", 0.05, 0.6)]
)
def test_unreachable_target_names_the_nearest_reachable(process, target, edge_h):
    design = make(process=process)
    with pytest.raises(DesignError) as err:
        inverse_h(design, parse_targets({"rows": [0.8, target]} if target > 1 else target, design))
    nearest = critical_pressure(10, 36, edge_h, 30, MAT.E_mpa, MAT.nu, "donnell").pcr_kpa
    msg = str(err.value)
    assert "out of reach" in msg and f"nearest reachable {nearest:.4g} kPa" in msg, msg
    assert f"h = {edge_h:.4g} mm" in msg and "\n" not in msg


def test_overlap_limits_the_thickest_wall():
    design = make(d=22)  # d - 2R = 2 mm < 0.3 R = 3 mm
    with pytest.raises(DesignError, match=r"no overlap 2R \+ h < d = 22 mm"):
        inverse_h(design, parse_targets(20, design))


def test_inverse_L_all_cells(templates, published):
    design = load_design(templates / "paper_L36.yaml")
    res = inverse_L(design, parse_targets(published["samples"][1]["pcr_experiment"], design))
    assert res.design.L > design.L  # the model overpredicts at L = 36, so a longer tube matches 0.79
    assert predict(res.design)[0].pcr_kpa == pytest.approx(0.79, rel=1e-4)
    with pytest.raises(DesignError, match="one L serves all cells"):
        inverse_L(design, parse_targets({"rows": [0.8] * 4}, design))


@pytest.mark.parametrize(
    ("target", "fragment"),
    [
        ("[1, 2]", "ambiguous"),
        ("{rows: [1]}", "rows = 2"),
        ("-3", "positive"),
        ("fast", "pressure"),
        ("{rows: [1, 2], cols: [1, 2]}", "exactly one key"),
    ],
)
def test_bad_targets_refused(target, fragment):
    with pytest.raises(DesignError, match=fragment):
        parse_targets(target, make())


# -- the FE-informed correction -----------------------------------------------------------------------
def test_fe_correction_with_a_constant_factor_needs_one_step():
    design = make()
    targets = parse_targets("{rows: [0.7, 1.5]}", design)

    def fe(d):  # an "FE model" that buckles 20 % lower than the analytical one
        return {(c.row, c.col): 0.8 * c.pcr_kpa for c in predict(d)}

    check = fe_corrected(partial(inverse_h, design), targets, fe, tol=0.005)
    assert check.converged and len(check.steps) == 2
    final = fe(check.result.design)
    for g in targets.groups:
        assert final[g.cells[0]] == pytest.approx(g.pcr_kpa, rel=0.005)
        # the analytical target was raised by exactly 1 / 0.8
        assert check.steps[1].analytical_target_kpa[g.label] == pytest.approx(g.pcr_kpa / 0.8, rel=1e-3)
    plain = inverse_h(design, targets).design
    assert check.result.design.h[0][0] > plain.h[0][0]  # a softer FE model asks for thicker walls


def test_fe_correction_with_another_theory(report):
    """The sanders variant as a synthetic FE: its ratio to donnell varies with h; the corrected h
    must match solving with sanders directly."""
    design = make(L=30)
    targets = parse_targets("{rows: [0.9, 2.5]}", design)

    def fe(d):
        return {(c.row, c.col): c.pcr_kpa for c in predict(d, "sanders")}

    check = fe_corrected(partial(inverse_h, design), targets, fe, tol=0.002, max_steps=8)
    assert check.converged
    direct = inverse_h(design, targets, "sanders").design  # solving with sanders itself
    for i in range(2):
        assert check.result.design.h[i][0] == pytest.approx(direct.h[i][0], rel=0.01)
    report(
        f"FE-corrected inverse (sanders as synthetic FE): {len(check.steps)} FE runs, h = "
        f"{check.result.design.h[0][0]:.4f} / {check.result.design.h[1][0]:.4f} mm vs direct "
        f"{direct.h[0][0]:.4f} / {direct.h[1][0]:.4f} mm"
    )


def test_fe_corrected_target_out_of_reach_is_explained():
    design = make()
    targets = parse_targets("{rows: [0.7, 5.0]}", design)  # row 1 near the thickest wall already

    def fe(d):
        return {(c.row, c.col): 0.5 * c.pcr_kpa for c in predict(d)}

    with pytest.raises(DesignError, match="after the FE correction .* out of reach.*nearest reachable"):
        fe_corrected(partial(inverse_h, design), targets, fe)


def test_fe_stage_hook_fails_cleanly_without_solve(monkeypatch):
    import sponge_fab.planning.fe_check as fe_check

    monkeypatch.setattr(fe_check, "FE_MODULE", "sponge_fab.no_such_stage")
    with pytest.raises(StageError, match="not part of this build"):
        solve_fe_pcr()


@pytest.mark.slow
def test_check_fe_with_the_real_fe_stage(templates, report):
    """The fluidic switch: targets 3.17 / 0.63 kPa, corrected by the shell FE until within 5 %."""
    design = load_design(templates / "fluidic2x1.yaml")
    targets = parse_targets({"cols": [3.17, 0.63]}, design)
    check = fe_corrected(partial(inverse_h, design), targets, solve_fe_pcr(), tol=0.05, max_steps=3)
    last = check.steps[-1].fe_kpa
    report(
        f"--check-fe fluidic2x1: {len(check.steps)} FE runs, FE pcr {last}, converged "
        f"{check.converged}, h = {check.result.design.h}"
    )
    assert check.converged
    h = check.result.design.h[0]
    assert h[0] > h[1]  # the 3.17 kPa channel keeps the thicker wall


# -- pressure windows ---------------------------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_margin_is_the_largest_published_error(model, published, templates, report):
    errs = [
        predict(load_design(templates / s["template"]), model)[0].pcr_kpa / s["pcr_experiment"] - 1
        for s in published["samples"]
    ]
    m = model_margin(model)
    assert m.rel == pytest.approx(max(abs(e) for e in errs), rel=1e-9)
    assert [e for _, e in m.errors] == pytest.approx(errs, rel=1e-9)
    report(f"window margin {model}: +-{100 * m.rel:.1f} % ({m.source})")


def test_gripper_window_and_measured_grasp(templates):
    design = load_design(templates / "gripper4x2.yaml")
    plan = pressure_windows(design)
    m = model_margin("donnell").rel
    (w,) = plan.windows
    cells = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    assert w.predicted.lo_kpa == pytest.approx(cells[(0, 0)])
    assert w.predicted.hi_kpa == pytest.approx(cells[(1, 0)])
    assert w.buckling.lo_kpa == pytest.approx(cells[(0, 0)] * (1 + m))
    assert w.buckling.hi_kpa == pytest.approx(cells[(1, 0)] * (1 - m))
    assert w.buckling.selective and plan.warnings == ()
    # the measured grasp pressures are used as they are, and labelled as user-supplied
    assert w.grasp.lo_kpa == pytest.approx(1.69) and w.grasp.hi_kpa == pytest.approx(4.05)
    assert "user-supplied" in plan.grasp_source and "measured" in plan.grasp_source
    assert all(g.kpa > cells[rc] for rc, g in plan.grasp.items())  # grasp lies above pcr


def test_narrow_window_flagged_and_ratio_widened():
    design = make(h={"rows": [1.5, 1.6]}, actuation={"grasp_ratio": 1.5})
    plan = pressure_windows(design)
    (w,) = plan.windows
    assert w.predicted.hi_kpa > w.predicted.lo_kpa  # two groups ...
    assert not w.buckling.selective  # ... but the model's error swallows the gap
    assert any("too narrow for selective actuation" in s for s in plan.warnings)
    m = model_margin("donnell").rel
    pcr = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    g = plan.grasp[(0, 0)]
    assert g.kpa == pytest.approx(1.5 * pcr[(0, 0)])
    assert (g.band.lo_kpa, g.band.hi_kpa) == pytest.approx((g.kpa * (1 - m), g.kpa * (1 + m)))
    assert "ratio" in plan.grasp_source and not w.grasp.selective
    wide = pressure_windows(make(h={"rows": [1.2, 2.8]}))
    assert wide.windows[0].buckling.hi_kpa >= wide.windows[0].buckling.lo_kpa * (1 + MIN_WINDOW_REL)


def test_predict_text_flags_narrow_windows_and_names_sources(tmp_path, templates):
    res = run("predict", templates / "gripper4x2.yaml")
    assert res.returncode == 0, res.stderr
    text = " ".join(res.stdout.split())
    assert "with the +-24.6 % margin 1.156-2.558 kPa" in text and "TOO NARROW" not in text
    assert "grasp window 1-2" in text and "1.690-4.050 kPa" in text and "user-supplied" in text
    narrow = tmp_path / "narrow.yaml"
    narrow.write_text(yaml.safe_dump({**BASE, "name": "narrow", "h": {"rows": [1.5, 1.6]}}))
    res = run("predict", narrow)
    assert res.returncode == 0 and "TOO NARROW" in res.stdout and "too narrow" in res.stdout


def test_measured_grasp_below_pcr_is_questioned():
    plan = pressure_windows(make(actuation={"grasp": 0.2}))
    assert any("below its predicted pcr" in s for s in plan.warnings)


def test_predict_json_has_windows(templates):
    res = run("predict", templates / "fluidic2x1.yaml", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["margin"]["rel"] == pytest.approx(model_margin("donnell").rel, rel=1e-5)
    (w,) = out["windows"]
    assert w["grasp_kpa"] == [0.92, 3.3] and w["selective"] is True
    assert "L25" in out["margin"]["source"] and out["grasp_source"].startswith("user-supplied")


@pytest.mark.parametrize(
    ("act", "fragment"),
    [
        ({"grasp": {"rows": [1.0]}}, "actuation.grasp.rows"),
        ({"grasp": -1}, "must be positive"),
        ({"grasp": 1, "grasp_ratio": 2}, "not both"),
        ({"grasp_ratio": 0.5}, "greater than 1"),
        ({"flow": "3 gal/s"}, "unknown flow unit"),
        ({"flows": 1}, "unknown key 'actuation.flows'"),
    ],
)
def test_actuation_keys_refused_in_one_line(act, fragment):
    with pytest.raises(DesignError) as err:
        make(actuation=act)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_actuation_units():
    a = make(actuation={"grasp": "0.2 psi", "flow": {"cols": ["60 mL/min", 2]}}).actuation
    assert a.grasp_kpa(1, 1) == pytest.approx(0.2 * 6.894757)
    assert (a.flow_ml_s(0, 0), a.flow_ml_s(0, 1)) == (pytest.approx(1.0), 2.0)


# -- mixing schedule ----------------------------------------------------------------------------------
def test_published_mixtures_reproduce_eta(published, report):
    cells = published["fluidic_2x1"]["cells"]
    q1, q2 = cells[0]["flow_mL_s"], cells[1]["flow_mL_s"]
    out = []
    for pct in published["fluidic_2x1"]["demonstrated_eta_percent"]:
        eta = pct / 100
        T = time_ratio(eta, q1, q2)
        assert 0 <= T <= 1
        assert concentration(1 - T, T, q1, q2) == pytest.approx(eta, abs=1e-12)
        out.append(f"{pct} % -> T = {T:.4f}")
    report("mixing (q1 = 2.5, q2 = 4 mL/s): " + ", ".join(out))


def test_schedule_endpoints():
    assert time_ratio(0.0, 2.5, 4.0) == 0.0
    top = max_ratio(2.5, 4.0)
    assert top == pytest.approx(4 / 6.5) and time_ratio(top, 2.5, 4.0) == 1.0
    for bad in (-0.01, top + 1e-6, 1.0):
        with pytest.raises(DesignError, match=r"must lie in \[0, 0.6154\]"):
            time_ratio(bad, 2.5, 4.0)


def test_schedule_states_hold_inside_their_windows(templates):
    design = load_design(templates / "fluidic2x1.yaml")
    zero = mixing_schedule(design, 0.0, volume_ml=50)
    assert zero.t2_s == 0 and zero.t1_s == pytest.approx(50 / 2.5)
    s = mixing_schedule(design, 0.2, volume_ml=100)
    assert (s.ch1.row, s.ch1.col, s.ch2.col) == (0, 0, 1)  # f1 in the high-pinch cell
    assert sum(s.volumes_ml) == pytest.approx(100) and s.volumes_ml[1] == pytest.approx(20)
    sp = s.setpoints
    assert sp.closed_kpa > 3.30  # above the pinch of cell 1: both closed
    assert 0.92 < sp.f1_only_kpa < 3.30  # between the pinch pressures: only fluid 1
    assert 0 <= sp.both_open_kpa < 0.92  # below the lower pinch: both open
    states = {state: p for _, p, state in s.program()}
    assert states == {
        "both closed": sp.closed_kpa,
        "fluid 1 only": sp.f1_only_kpa,
        "both open": sp.both_open_kpa,
    }
    top = mixing_schedule(design, max_ratio(2.5, 4.0), total_time_s=10)
    assert top.t1_s == 0 and top.t2_s == 10


def test_schedule_with_ratio_pinch_uses_the_margin(templates):
    raw = yaml.safe_load((templates / "fluidic2x1.yaml").read_text())
    raw["actuation"] = {"grasp_ratio": 1.3, "flow": {"cols": [2.5, 4.0]}}
    design = design_from_dict(raw)
    s = mixing_schedule(design, 0.3, total_time_s=60)
    m = model_margin("donnell").rel
    pcr = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    assert s.setpoints.f1_only_band.lo_kpa == pytest.approx(1.3 * pcr[(0, 1)] * (1 + m))
    assert s.setpoints.f1_only_band.hi_kpa == pytest.approx(1.3 * pcr[(0, 0)] * (1 - m))
    assert "ratio" in s.ch1.pinch.source


def test_schedule_cli_json_csv_png(tmp_path, templates):
    out = tmp_path / "mix.csv"
    res = run(
        "schedule", templates / "fluidic2x1.yaml", "--ratio", "40%", "--time", "60", "-o", out, "--json"
    )
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert {"ratio", "T", "t1_s", "t2_s"} <= set(d)
    assert d["ratio"] == 0.4 and d["t1_s"] + d["t2_s"] == pytest.approx(60)
    assert concentration(d["t1_s"], d["t2_s"], 2.5, 4.0) == pytest.approx(0.4, abs=1e-12)
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["time_s", "pressure_kpa", "state"] and len(rows) == 7
    assert float(rows[-1][0]) == pytest.approx(60, rel=1e-5)
    assert out.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--ratio", "0.9", "--volume", "10"], "must lie in [0, 0.6154]"),
        (["--ratio", "lots", "--volume", "10"], "--ratio"),
        (["--ratio", "0.2"], "--volume"),
        (["--ratio", "0.2", "--volume", "-5"], "must be positive"),
    ],
)
def test_schedule_cli_bad_input(tmp_path, templates, args, fragment):
    out = tmp_path / "mix.csv"
    res = run("schedule", templates / "fluidic2x1.yaml", *args, "-o", out)
    assert fragment in assert_one_line_error(res, 2)
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_schedule_needs_flows(templates):
    res = run("schedule", templates / "gripper4x2.yaml", "--ratio", "0.2", "--volume", "10")
    assert "actuation.flow" in assert_one_line_error(res, 2)


# -- the design command -------------------------------------------------------------------------------
def test_design_cli_writes_a_design_that_loads_back(tmp_path, templates):
    out = tmp_path / "grip_tuned.yaml"
    res = run("design", templates / "gripper4x2.yaml", "--target", "{rows: [0.94, 3.71]}", "-o", out)
    assert res.returncode == 0, res.stderr
    new = load_design(out)
    assert new.name == "grip_tuned" and new.L == 35 and new.actuation is None  # measured grasp dropped
    pcr = {(c.row, c.col): c.pcr_kpa for c in predict(new)}
    assert pcr[(0, 2)] == pytest.approx(0.94, rel=1e-3) and pcr[(1, 3)] == pytest.approx(3.71, rel=1e-3)
    assert "dropped" in out.read_text()
    res = run(
        "design",
        templates / "gripper4x2.yaml",
        "--target",
        "{rows: [0.94, 3.71]}",
        "-o",
        out,
        "--model",
        "sanders",
        "--json",
        "--force",  # the file of the first run is replaced only when asked (issue 40)
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["model"] == "sanders"
    new = load_design(out)
    assert new.model == "sanders" and predict(new)[4].pcr_kpa == pytest.approx(3.71, rel=1e-3)


def test_design_cli_bad_input_exit_2_keeps_earlier_output(tmp_path, templates):
    out = tmp_path / "keep.yaml"
    out.write_text("earlier good output\n")
    for args in (
        ["--target", "{rows: [0.94, 40]}"],
        ["--target", "[1, 2]"],
        ["--target", "1", "--vary", "R"],
        ["--target", "{rows: [1, 2]}", "--vary", "L"],
    ):
        res = run("design", templates / "gripper4x2.yaml", *args, "-o", out)
        assert_one_line_error(res, 2)
        assert out.read_text() == "earlier good output\n"
    line = assert_one_line_error(
        run("design", templates / "gripper4x2.yaml", "--target", "{rows: [0.94, 40]}", "-o", out), 2
    )
    assert "nearest reachable 5.597 kPa" in line


@pytest.mark.slow
def test_design_cli_check_fe_with_the_fe_stage(tmp_path, templates):
    out = tmp_path / "fe.yaml"
    res = run(
        "design",
        templates / "fluidic2x1.yaml",
        "--target",
        "{cols: [3.17, 0.63]}",
        "-o",
        out,
        "--check-fe",
        "--fe-tol",
        "0.05",
    )
    assert res.returncode == 0, res.stderr
    h = load_design(out).h[0]
    # the shell FE asks for a thicker f1 wall than the analytical model's 2.5 mm (2.89 mm measured)
    assert h[0] > 2.6 and abs(h[1] - 1.5) < 0.1


# -- predicted grasp / pinch pressures: contact onsets of an inflation (--onsets) ----------------
def _onsets_file(tmp_path, design, onsets, supports="side walls fixed", key=None):
    """An inflate.json as 'sponge-fab inflate' writes it (the keys the planners read)."""
    cells = [
        {
            "row": c.row,
            "col": c.col,
            "object_diameter_mm": design.actuation.object_mm(c.row, c.col),
            "contact_kpa": onsets.get((c.row, c.col)),
        }
        for c in design.cells
    ]
    path = tmp_path / "inflate.json"
    data = {"design": design.name, "design_key": key or design.inflation_key(), "supports": supports}
    path.write_text(json.dumps({**data, "cells": cells}))
    return path


def _fluidic_with_tubes(templates, keep_grasp: bool):
    text = (templates / "fluidic2x1.yaml").read_text()
    if not keep_grasp:
        text = text.replace("  grasp:\n    cols: [3.30, 0.92]   # kPa\n", "")
    text = text.replace("  source:", "  object_diameter: {cols: [6.35, 6.35]}\n  source:")
    return design_from_dict(yaml.safe_load(text))


def test_predicted_onsets_fill_the_grasp_windows_with_their_margin(tmp_path, templates):
    from sponge_fab.planning.onsets import PREDICTED, load_onsets, onset_margin

    design = _fluidic_with_tubes(templates, keep_grasp=False)
    assert design.actuation.grasp is None
    onsets = load_onsets(_onsets_file(tmp_path, design, {(0, 0): 3.4, (0, 1): 1.1}), design)
    plan = pressure_windows(design, onsets=onsets)
    m = onset_margin().rel
    assert 0.2 < m < 0.3  # the nonlinear path's largest pcr error on the published samples (L25)
    assert plan.grasp_source == PREDICTED
    hold = plan.grasp[(0, 1)]
    assert hold.kpa == 1.1 and hold.band.lo_kpa == pytest.approx(1.1 * (1 - m))
    (w,) = plan.windows  # thin tube (0, 1) pinched, thick (0, 0) not: 1.1 (1 + m) .. 3.4 (1 - m)
    assert w.grasp.lo_kpa == pytest.approx(1.1 * (1 + m)) and w.grasp.hi_kpa == pytest.approx(3.4 * (1 - m))


def test_measured_grasp_wins_over_a_predicted_onset(tmp_path, templates):
    from sponge_fab.planning.onsets import load_onsets

    design = _fluidic_with_tubes(templates, keep_grasp=True)
    onsets = load_onsets(_onsets_file(tmp_path, design, {(0, 0): 3.4, (0, 1): 1.1}), design)
    plan = pressure_windows(design, onsets=onsets)
    assert plan.grasp[(0, 1)].kpa == pytest.approx(0.92) and plan.grasp_source.startswith("user-supplied")


def test_schedule_uses_predicted_pinch_onsets(tmp_path, templates):
    from sponge_fab.planning.onsets import PREDICTED, load_onsets

    design = _fluidic_with_tubes(templates, keep_grasp=False)
    onsets = load_onsets(_onsets_file(tmp_path, design, {(0, 0): 3.4, (0, 1): 1.1}), design)
    sched = mixing_schedule(design, 0.2, volume_ml=100, onsets=onsets)
    assert (sched.ch1.row, sched.ch1.col) == (0, 0) and sched.ch1.pinch.kpa == 3.4
    assert sched.as_dict()["pinch_source"] == PREDICTED
    with pytest.raises(DesignError, match="predicted onsets: --onsets"):
        mixing_schedule(design, 0.2, volume_ml=100)


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        ("other design", "made for another design"),
        ("periodic", "periodic-cell inflation stands for an infinite uniform array"),
        ("not reached", "does not reach its 6.35 mm object on that path"),
        ("not json", "not a JSON file"),
    ],
)
def test_bad_onsets_file_exits_2_with_one_line(tmp_path, templates, kind, words):
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    design = _fluidic_with_tubes(templates, keep_grasp=False)
    design_file = tmp_path / "fluidic.yaml"
    design_file.write_text(
        (templates / "fluidic2x1.yaml")
        .read_text()
        .replace("  grasp:\n    cols: [3.30, 0.92]   # kPa\n", "")
        .replace("  source:", "  object_diameter: {cols: [6.35, 6.35]}\n  source:")
    )
    onsets = {(0, 0): 3.4, (0, 1): None if kind == "not reached" else 1.1}
    path = _onsets_file(
        tmp_path,
        design,
        onsets,
        supports="periodic 2x2 cell" if kind == "periodic" else "side walls fixed",
        key="0123456789abcdef" if kind == "other design" else None,
    )
    if kind == "not json":
        path.write_text("{cells: oops")
    res = CliRunner().invoke(app, ["predict", str(design_file), "--onsets", str(path)])
    assert res.exit_code == 2 and words in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1
    ok = _onsets_file(tmp_path, design, {(0, 0): 3.4, (0, 1): 1.1})
    res = CliRunner().invoke(app, ["predict", str(design_file), "--onsets", str(ok)])
    assert res.exit_code == 0 and "predicted (nonlinear FE contact onset)" in res.output, res.output
