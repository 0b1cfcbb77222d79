"""Property tests: every valid design gives a body that is a volume of the closed-form size;
every invalid one is refused before any geometry is built."""

from __future__ import annotations

import math

import manifold3d as mf
import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import sponge_fab.export.body as body_stage
from sponge_fab.cli.app import app
from sponge_fab.design import design_from_dict
from sponge_fab.design.model import INLET_MARGIN_MM, MIN_L_OVER_R
from sponge_fab.errors import DesignError
from sponge_fab.geometry import (
    body_bounds,
    body_manifold,
    body_solid,
    body_volume_mm3,
    pores,
    to_trimesh,
)
from sponge_fab.geometry.manifold_api import disjoint_union
from sponge_fab.geometry.mesh import passage

INSIDE = 1 - 1e-9  # keeps a value drawn at its limit inside it despite rounding
SETTINGS = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def valid_designs(draw) -> dict:
    """Designs inside every rule of the design model, drawn across its whole range."""
    rows, cols = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    R = draw(st.floats(2.0, 20.0))
    h = [[draw(st.floats(0.05, 0.35)) * R for _ in range(cols)] for _ in range(rows)]
    d = 2 * R + max(map(max, h)) + draw(st.floats(0.3, 10.0))
    t, a = draw(st.floats(1.0, 5.0)), draw(st.floats(1.0, 6.0))
    tube = draw(st.floats(1.0, 6.0))
    bore_d, boss_d = tube / 2, tube + 4
    L_min = max(bore_d + 2 * INLET_MARGIN_MM, boss_d - 2 * t, MIN_L_OVER_R * R) + 0.1
    L = draw(st.floats(L_min, 80.0))
    z_max = min(L / 2 - bore_d / 2 - INLET_MARGIN_MM, L / 2 + t - boss_d / 2)
    side = draw(st.sampled_from(["-x", "+x", "-y", "+y"]))
    wall = cols * d if side.endswith("y") else rows * d
    assume(wall >= boss_d)  # otherwise no offset keeps the boss on the wall
    return {
        "name": "prop",
        "material": "elite-double-8",
        "rows": rows,
        "cols": cols,
        "d": d,
        "R": R,
        "L": L,
        "t": t,
        "a": a,
        "h": h,
        "inlet": {
            "side": side,
            "tube_od": tube,
            "fitting": draw(st.sampled_from(["barb", "push-fit"])),
            "z": draw(st.floats(-1.0, 1.0)) * z_max * INSIDE,
            "offset": draw(st.floats(-1.0, 1.0)) * (wall / 2 - boss_d / 2) * INSIDE,
        },
    }


@SETTINGS
@given(valid_designs())
def test_valid_designs_give_a_valid_volume(data):
    design = design_from_dict(data)
    solid = body_manifold(design)
    mesh = to_trimesh(solid)
    assert mesh.is_volume and mesh.body_count == 1
    assert solid.genus() == 2 * design.rows * design.cols
    assert abs(mesh.volume / body_volume_mm3(design) - 1) < 0.005
    lo, hi = body_bounds(design)
    assert mesh.bounds.ravel().tolist() == pytest.approx([*lo, *hi], abs=1e-6)
    exact = body_solid(design)
    assert exact.isValid()
    assert exact.Volume() == pytest.approx(body_volume_mm3(design), rel=1e-7)
    assert _passage_cuts(design) == (0.0, 0.0)


def _passage_cuts(design) -> tuple[float, float]:
    """Volumes (mm^3) the inlet passage takes out of the plates and out of the cylinders."""
    a, t, L = design.a, design.t, design.L
    wx, wy = design.cols * design.d, design.rows * design.d
    tool = passage(design)
    plates = disjoint_union(
        [
            mf.Manifold.cube((wx + 2 * a, wy + 2 * a, t)).translate((-a, -a, 0.0)),
            mf.Manifold.cube((wx + 2 * a, wy + 2 * a, t)).translate((-a, -a, t + L)),
        ]
    )
    cylinders = disjoint_union(
        [
            mf.Manifold.cylinder(L + 2 * t, p.r_out, p.r_out, 64).translate((p.x, p.y, 0.0))
            for p in pores(design)
        ]
    )
    return (tool ^ plates).volume(), (tool ^ cylinders).volume()


def _break(data: dict, rule: str, amount: float) -> dict:
    """Break one rule of a valid design by ``amount`` (> 0) beyond its limit."""
    data = {**data, "inlet": dict(data["inlet"])}
    h_max = max(map(max, data["h"]))
    R, t, L = data["R"], data["t"], data["L"]
    inlet = data["inlet"]
    if rule == "h_ge_R":
        data["h"] = [[R * (1 + amount)] + row[1:] for row in data["h"]]
        data["d"] = 4 * R * (1 + amount) + 1
    elif rule == "pores_overlap":
        data["d"] = 2 * R + h_max - amount
    elif rule == "h_not_positive":
        data["h"] = [[-amount] + row[1:] for row in data["h"]]
    elif rule == "bore_cuts_plate":
        inlet["z"] = math.copysign(L / 2 - inlet["tube_od"] / 4 - INLET_MARGIN_MM + amount, inlet["z"])
    elif rule == "boss_too_tall":
        inlet["tube_od"] = L + 2 * t - 4 + amount
    elif rule == "boss_off_wall":
        wall = data["cols"] * data["d"] if inlet["side"].endswith("y") else data["rows"] * data["d"]
        inlet["offset"] = wall / 2 - (inlet["tube_od"] + 4) / 2 + amount
    return data


RULES = ["h_ge_R", "pores_overlap", "h_not_positive", "bore_cuts_plate", "boss_too_tall", "boss_off_wall"]


@SETTINGS
@given(valid_designs(), st.sampled_from(RULES), st.floats(0.01, 5.0))
def test_invalid_designs_are_refused_before_geometry(tmp_path_factory, data, rule, amount):
    bad = _break(data, rule, amount)
    with pytest.raises(DesignError):
        design_from_dict(bad)
    folder = tmp_path_factory.mktemp("bad")
    path = folder / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))

    def forbidden(*args, **kwargs):
        raise AssertionError("geometry must not be built for an invalid design")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(body_stage, "body_mesh", forbidden)
        mp.setattr(body_stage, "body_solid", forbidden)
        res = CliRunner().invoke(app, ["body", str(path), "-o", str(folder / "out")])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and res.output.startswith("error:")
    assert not (folder / "out").exists()
