"""The analytical shell model against closed forms and the published table."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from sponge_fab.analytical import MODELS, actuation_groups, critical_pressure, predict
from sponge_fab.analytical.shell import donnell_closed_form, mode_pressures, ring_limit
from sponge_fab.design import load_design, material_cards

MAT = material_cards()["elite-double-8"]
E, NU = MAT.E_mpa, MAT.nu


@pytest.mark.parametrize("L", [25.0, 36.0, 46.0, 80.0])
@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_energy_donnell_equals_closed_form(L, n):
    got = float(mode_pressures(10, L, 1.5, 30, E, NU, n, 1, "donnell"))
    assert got == pytest.approx(donnell_closed_form(10, L, 1.5, 30, E, NU, n), rel=1e-9)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("n", [2, 3, 4])
def test_long_tube_tends_to_ring_buckling(model, n):
    """No axial load, L -> infinity: sanders -> (n^2-1)D/R^3, donnell -> n^2 D/R^3."""
    ratio = [
        float(mode_pressures(10, L, 0.5, 30, E, NU, n, 1, model, axial=False))
        / ring_limit(10, 0.5, E, NU, n, model)
        for L in (1e2, 1e4, 1e5)
    ]
    # a finite tube is stiffer; the long tube lands on the ring limit (Sanders keeps a
    # thickness correction of order (h/R)^2 / 12 = 2e-4 here)
    assert ratio[0] > 1.01
    assert abs(ratio[1] - 1) < 1e-3 and abs(ratio[2] - 1) < 1e-3
    p = ratio[2] * ring_limit(10, 0.5, E, NU, n, model)
    if model == "sanders":  # the refined model really is (n^2-1), not n^2
        D = E * 0.5**3 / (12 * (1 - NU**2))
        assert abs(p / (n * n * D / 1e3) - 1) > 0.05


def test_long_tube_picks_n2():
    assert critical_pressure(10, 1e4, 0.5, 30, E, NU, "sanders", axial=False).n == 2


@pytest.mark.parametrize("model", MODELS)
def test_lobe_count_rises_with_R_over_L(model):
    rbar = np.linspace(0.1, 0.8, 60)
    ns = [critical_pressure(10, 10 / rb, 1.5, 30, E, NU, model).n for rb in rbar]
    assert all(b >= a for a, b in zip(ns, ns[1:], strict=False))
    assert ns[0] == 2 and ns[-1] >= 4


def test_axial_tension_delays_buckling():
    free = critical_pressure(10, 36, 1.5, 30, E, NU, "donnell", axial=False).pcr_mpa
    loaded = critical_pressure(10, 36, 1.5, 30, E, NU, "donnell").pcr_mpa
    assert loaded > free


def test_published_samples_donnell(published, templates):
    for s in published["samples"]:
        design = load_design(templates / s["template"])
        cells = predict(design, "donnell")
        b = cells[0].buckling
        assert {c.pcr_kpa for c in cells} == {cells[0].pcr_kpa}  # uniform design
        assert b.pcr_kpa == pytest.approx(s["pcr_analytical"], rel=0.10), s["id"]
        assert (b.n, b.m) == (s["n"], 1), s["id"]


def test_report_variant_errors_against_measurement(published, templates, report):
    """Prints each variant's error against the measured pcr (also tabulated in docs)."""
    worst = {}
    for model in MODELS:
        errs = []
        for s in published["samples"]:
            b = predict(load_design(templates / s["template"]), model)[0].buckling
            err = b.pcr_kpa / s["pcr_experiment"] - 1
            errs.append(abs(err))
            report(
                f"analytical {model:8s} {s['id']}: pcr = {b.pcr_kpa:.3f} kPa (n = {b.n}) vs "
                f"measured {s['pcr_experiment']:.2f} kPa (n = {s['n']}): {100 * err:+.1f} %"
            )
        worst[model] = max(errs)
        report(f"analytical {model:8s} mean |error| = {100 * np.mean(errs):.1f} %")
    # both variants stay within 30 % of every measurement
    assert max(worst.values()) < 0.30


def test_gripper_rows_ordered_with_window(published, templates):
    design = load_design(templates / "gripper4x2.yaml")
    groups = actuation_groups(predict(design))
    assert len(groups) == 2
    thin, thick = groups
    assert set(thin.cells) == {(0, j) for j in range(4)}
    assert set(thick.cells) == {(1, j) for j in range(4)}
    assert thick.pcr_min_kpa > 2.5 * thin.pcr_max_kpa  # a clear window between the rows
    pub = published["gripper_4x2"]["rows"]
    assert thin.pcr_max_kpa == pytest.approx(pub[0]["pcr_analytical"], rel=0.10)
    assert thick.pcr_min_kpa == pytest.approx(pub[1]["pcr_analytical"], rel=0.10)


def test_fluidic_cells_ordered(published, templates):
    design = load_design(templates / "fluidic2x1.yaml")
    cells = {(c.row, c.col): c.pcr_kpa for c in predict(design)}
    assert cells[(0, 1)] < cells[(0, 0)] / 3  # the thin f2 cell pinches well before f1
    pub = published["fluidic_2x1"]["cells"]
    assert cells[(0, 1)] == pytest.approx(pub[1]["pcr"], rel=0.10)


def test_predict_json_cli(templates):
    res = subprocess.run(
        [sys.executable, "-m", "sponge_fab", "predict", str(templates / "gripper4x2.yaml"), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    out = json.loads(res.stdout)
    assert out["design"] == "gripper4x2" and len(out["cells"]) == 8
    c = out["cells"][0]
    assert set(c) == {"row", "col", "h_mm", "pcr_kpa", "n", "m"}
    assert (c["row"], c["col"], c["h_mm"]) == (0, 0, 1.5)
    design = load_design(templates / "gripper4x2.yaml")
    assert c["pcr_kpa"] == pytest.approx(predict(design)[0].pcr_kpa, rel=1e-6)


def test_map_cli_writes_png_and_csv(tmp_path, templates):
    png = tmp_path / "map.png"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "sponge_fab",
            "map",
            "-o",
            str(png),
            "--points",
            "40",
            "--design",
            str(templates / "paper_L36.yaml"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = (tmp_path / "map.csv").read_text().splitlines()
    assert rows[0] == "h_over_R,R_over_L,pcr_over_E,n,m" and len(rows) == 1 + 3 * 40
    # the map's nondimensional value equals the dimensional model at the same geometry
    hr, rb, pb, n, _ = rows[1].split(",")
    b = critical_pressure(10, 10 / float(rb), 10 * float(hr), 30, E, NU, "donnell")
    assert float(pb) == pytest.approx(b.pcr_mpa / E, rel=1e-4) and int(n) == b.n
    assert math.isclose(float(rb), 0.1)


def test_closed_form_pencil_eigenvalue_is_lapacks():
    """The element-wise 3 x 3 solver of mode_pressures against numpy's eigvalsh on random pencils,
    and on the cases its formula divides through: A a multiple of I (all three equal), a double
    largest eigenvalue, a double smallest one. Near a double largest eigenvalue the arccos loses
    half the digits (2e-8 relative measured), far below the model's own error."""
    from sponge_fab.analytical.shell import largest_pencil_eigenvalue

    rng = np.random.default_rng(3)
    X = rng.standard_normal((5000, 3, 3))
    S = X @ np.swapaxes(X, -1, -2) + 0.05 * np.eye(3)
    G = rng.standard_normal((5000, 3, 3))
    M = G + np.swapaxes(G, -1, -2)
    C = np.linalg.cholesky(S)
    Ci = np.linalg.inv(C)
    ref = np.linalg.eigvalsh(Ci @ M @ np.swapaxes(Ci, -1, -2))[:, -1]
    scale = np.abs(ref).max()
    assert np.max(np.abs(largest_pencil_eigenvalue(S, M) - ref)) < 1e-10 * scale
    special = np.stack([np.diag([2.0, 2.0, 2.0]), np.diag([3.0, 3.0, -1.0]), np.diag([5.0, -2.0, -2.0])])
    assert largest_pencil_eigenvalue(np.broadcast_to(np.eye(3), special.shape), special) == pytest.approx(
        [2.0, 3.0, 5.0], rel=1e-7
    )
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        largest_pencil_eigenvalue(-np.eye(3), np.eye(3))  # as numpy's cholesky: never a silent inf
