"""The design model: templates load, every unbuildable design is refused with one clear line."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from sponge_fab.design import design_from_dict, load_design, material_cards
from sponge_fab.errors import DesignError

BASE = {
    "name": "t",
    "material": "elite-double-8",
    "rows": 2,
    "cols": 3,
    "d": 30,
    "R": 10,
    "L": 36,
    "t": 3,
    "a": 3,
    "h": 1.5,
}


def make(**over):
    return design_from_dict({**BASE, **over})


def test_templates_load(templates):
    names = sorted(p.stem for p in templates.glob("*.yaml"))
    assert names == ["fluidic2x1", "gripper4x2", "paper_L25", "paper_L36", "paper_L46"]
    for p in templates.glob("*.yaml"):
        d = load_design(p)
        assert d.name == p.stem
        assert len(d.h) == d.rows and all(len(r) == d.cols for r in d.h)


def test_material_card_from_published_c10_d1(published):
    card = material_cards()["elite-double-8"]
    mu = 2 * published["material"]["C10_MPa"]
    k = 2 / published["material"]["D1_per_MPa"]
    assert card.shear_modulus_mpa == pytest.approx(mu, rel=1e-9)
    assert card.bulk_modulus_mpa == pytest.approx(k, rel=1e-6)
    assert card.E_mpa == pytest.approx(0.234, abs=5e-4)


def test_gripper_rows_and_fluidic_cols(templates):
    g = load_design(templates / "gripper4x2.yaml")
    assert (g.rows, g.cols) == (2, 4)
    assert g.h == ((1.5,) * 4, (2.5,) * 4)
    f = load_design(templates / "fluidic2x1.yaml")
    assert f.h == ((2.5, 1.5),)


@pytest.mark.parametrize(
    ("h", "expected"),
    [
        (2.0, ((2.0,) * 3,) * 2),
        ({"rows": [1, 2]}, ((1.0,) * 3, (2.0,) * 3)),
        ({"cols": [1, 2, 3]}, ((1.0, 2.0, 3.0),) * 2),
        ([[1, 2, 1], [2, 1, 2]], ((1.0, 2.0, 1.0), (2.0, 1.0, 2.0))),
        ("0.06 in", ((1.524,) * 3,) * 2),
    ],
)
def test_h_forms(h, expected):
    got = make(h=h).h
    flat = [v for row in got for v in row]
    assert flat == pytest.approx([v for row in expected for v in row])
    assert len(got) == 2 and all(len(row) == 3 for row in got)


def test_units_accepted():
    d = make(L="3.6 cm", d="30 mm", material={"E": "0.3 MPa", "nu": 0.45})
    assert d.L == pytest.approx(36.0)
    assert d.material.E_mpa == pytest.approx(0.3)
    assert make(material={"E": 300, "nu": 0.45}).material.E_mpa == pytest.approx(0.3)  # kPa


@pytest.mark.parametrize(
    ("over", "fragments"),
    [
        ({"h": 3.0, "d": 22}, ["h[0][0]", "3 mm", "overlap", "2R + h = 23", "d = 22"]),
        ({"h": 10.0, "d": 40}, ["h[0][0]", "10 mm", "thinner than the radius"]),
        ({"h": {"rows": [1.5]}}, ["h.rows", "1 values", "rows = 2"]),
        ({"h": [1.5, 1.5]}, ["h", "ambiguous"]),
        ({"h": [[1, 1, 1]]}, ["h", "1 rows", "rows = 2"]),
        ({"h": -1}, ["h", "-1", "positive"]),
        ({"R": 0}, ["R", "0", "positive"]),
        ({"L": "5 furlongs"}, ["L", "furlongs", "unknown length unit"]),
        ({"rows": "two"}, ["rows", "two", "whole number"]),
        ({"colour": "red"}, ["unknown key 'colour'"]),
        ({"material": "unobtainium"}, ["material", "unobtainium", "elite-double-8"]),
        ({"inlet": {"tube_od": 40}}, ["inlet.tube_od", "40", "does not fit"]),
        ({"inlet": {"z": 17}}, ["inlet.z", "17", "cut a plate"]),
        ({"inlet": {"offset": 28}}, ["inlet.offset", "28", "runs off the -x wall"]),
        ({"inlet": {"side": "top"}}, ["inlet.side", "top"]),
        ({"process": "laser"}, ["process", "laser", "fdm-0.4", "resin"]),
        ({"model": "timoshenko"}, ["model", "timoshenko", "donnell", "sanders"]),
    ],
)
def test_invalid_designs_refused(over, fragments):
    with pytest.raises(DesignError) as err:
        make(**over)
    msg = str(err.value)
    assert "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg


def test_missing_key_named():
    data = dict(BASE)
    del data["L"]
    with pytest.raises(DesignError, match="missing required key 'L'"):
        design_from_dict(data)


@pytest.mark.parametrize(
    "rename, expected",
    [
        (
            ("material", "materail"),
            "missing required key 'material'; the key 'materail' is unknown: did you mean 'material'?",
        ),
        (("L", "l"), "missing required key 'L'; the key 'l' is unknown: did you mean 'L'?"),
    ],
)
def test_a_misspelt_required_key_names_both_keys(rename, expected):
    """Issue 39 (7): the misspelling that is right there is named beside the missing key."""
    old, new = rename
    data = dict(BASE)
    data[new] = data.pop(old)
    with pytest.raises(DesignError) as err:
        design_from_dict(data)
    assert str(err.value) == f"design: {expected}"


def test_a_misspelt_optional_key_gets_a_did_you_mean():
    data = {**BASE, "actuaton": {}}
    with pytest.raises(DesignError, match=r"unknown key 'actuaton' \(did you mean 'actuation'\?"):
        design_from_dict(data)
    data = {**BASE, "inlet": {"side": "-x", "tubeod": 4}}
    with pytest.raises(DesignError, match=r"unknown key 'inlet.tubeod' \(did you mean 'inlet.tube_od'\?"):
        design_from_dict(data)
    with pytest.raises(DesignError) as err:
        design_from_dict({**BASE, "zzz": 1})
    assert "did you mean" not in str(err.value)  # nothing close: no guess


def test_thin_shell_warning():
    assert make(h=1.5).warnings() == []
    assert "h/R = 0.35" in make(h=3.5, d=40).warnings()[0]


def test_design_is_immutable():
    d = make()
    with pytest.raises(Exception):  # noqa: B017 - pydantic raises its own frozen error
        d.R = 5  # type: ignore[misc]
    assert d.replace(L=20).L == 20 and d.L == 36
    assert d.replace(h={"rows": [1, 2]}).h[1] == (2.0, 2.0, 2.0)
    with pytest.raises(DesignError, match="overlap"):
        d.replace(d=21)


@pytest.mark.parametrize(
    "content",
    ["rows: [\n", "just a string\n", yaml.safe_dump({**BASE, "h": {"rows": [1]}})],
)
def test_cli_bad_input_one_line_exit_2(tmp_path, content):
    f = tmp_path / "bad.yaml"
    f.write_text(content)
    res = subprocess.run(
        [sys.executable, "-m", "sponge_fab", "predict", str(f)], capture_output=True, text=True
    )
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), res.stderr


def test_cli_missing_file_exit_2(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "sponge_fab", "predict", str(tmp_path / "no.yaml")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "cannot read design file" in res.stderr


def test_replace_keeps_measured_grasp_pressures(templates):
    """Grasp pressures are held in MPa and read in kPa: a copy must not rescale them."""
    d = load_design(templates / "gripper4x2.yaml")
    r = d.replace(L=34.0)
    assert r.actuation.grasp == d.actuation.grasp
    assert r.actuation.grasp_kpa(0, 0) == pytest.approx(1.69)
