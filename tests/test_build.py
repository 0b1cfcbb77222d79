"""``sponge-fab build`` end to end: files, manifest numbers, volumes, report, bad input, atomicity."""

from __future__ import annotations

import hashlib
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh
import yaml

from sponge_fab.analytical import predict
from sponge_fab.build import BuildOptions, build
from sponge_fab.design import load_design
from sponge_fab.errors import StageError
from sponge_fab.geometry import body_volume_mm3

build_mod = importlib.import_module("sponge_fab.build")  # the module (sponge_fab.build is the function)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sponge_fab", *map(str, args)], capture_output=True, text=True
    )


def tree_digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def fe_build(tmp_path_factory, templates):
    """The one real FE build of the fast suite: the 2x1 fluidic switch at coarse fidelity."""
    out = tmp_path_factory.mktemp("fe") / "fluidic"
    res = run_cli("build", templates / "fluidic2x1.yaml", "-o", out, "--fidelity", "coarse")
    assert res.returncode == 0, res.stderr
    return out, res


def test_build_writes_every_output(fe_build):
    out, res = fe_build
    for name in (
        "manifest.json",
        "report.html",
        "casting.md",
        "fluidic2x1_body.stl",
        "fluidic2x1_body.step",
        "fluidic2x1_body.3mf",
        "fe/fe_modes.vtu",
        "fe/fe_result.json",
        "fe/fe_mode1.png",
        "fe/fe_convergence.png",
    ):
        assert (out / name).is_file(), name
    assert not list(out.parent.glob(".*partial"))  # no temporary folder left behind
    assert "predictions per cell" in res.stdout and "FE mode 1" in res.stdout


def test_manifest_lists_every_file_in_out_with_its_sha256(fe_build):
    out, _ = fe_build
    m = json.loads((out / "manifest.json").read_text())
    listed = {f["path"]: f["sha256"] for f in m["files"]}
    on_disk = {p.relative_to(out).as_posix(): p for p in out.rglob("*") if p.is_file()}
    assert set(on_disk) - {"manifest.json"} == set(listed)  # nothing unlisted, nothing missing
    for rel, digest in listed.items():
        assert hashlib.sha256(on_disk[rel].read_bytes()).hexdigest() == digest, rel
    assert [f["path"] for f in m["files"]] == sorted(listed)
    for must in (
        "casting.md",
        "report.html",
        "fe/fe_result.json",
        "fe/fe_modes.vtu",
        "fe/fe_modes.pvd",
        "fe/fe_modes/mode_01.vtu",
    ):
        assert must in listed, must
    assert any(k.startswith("report_files/") for k in listed)


def test_manifest_numbers_match_the_library(fe_build, templates):
    out, _ = fe_build
    m = json.loads((out / "manifest.json").read_text())
    design = load_design(templates / "fluidic2x1.yaml")
    lib = {(c.row, c.col): c for c in predict(design)}
    fe = json.loads((out / "fe" / "fe_result.json").read_text())
    fe_cells = {(c["row"], c["col"]): c for c in fe["cells"]}
    assert len(m["cells"]) == 2
    for cell in m["cells"]:
        key = (cell["row"], cell["col"])
        assert cell["h_mm"] == lib[key].h_mm
        assert cell["analytical"]["pcr_kpa"] == pytest.approx(lib[key].pcr_kpa, rel=1e-6)
        assert cell["analytical"]["n"] == lib[key].buckling.n
        # one mode per cell: pcr, n and the mode number are the FE result's, n_mode1 its mode-1 n
        for k in ("mode", "n", "n_mode1"):
            assert cell["fe"][k] == fe_cells[key][k]
        assert cell["fe"]["pcr_kpa"] == pytest.approx(fe_cells[key]["pcr_kpa"], rel=1e-6)
        assert cell["fe"]["pcr_kpa"] == pytest.approx(fe["modes"][cell["fe"]["mode"] - 1]["pcr_kpa"])
    assert m["fe"]["pcr_kpa"] == pytest.approx(fe["pcr_kpa"])
    assert m["fe"]["pattern"] == fe["pattern"] and len(m["fe"]["modes"]) >= 3
    b = m["build"]
    sha = hashlib.sha256((templates / "fluidic2x1.yaml").read_bytes()).hexdigest()
    assert b["design_file_sha256"] == sha
    assert {"sponge-fab", "ngsolve", "cadquery", "manifold3d"} <= set(b["versions"])
    assert all(c["status"] in ("pass", "warn") for c in b["checks"]) and len(b["checks"]) >= 8
    roles = {p["role"] for p in m["parts"]}
    assert roles == {"body", "mold"}
    for p in m["parts"]:
        for fmt, rel in p["files"].items():
            assert hashlib.sha256((out / rel).read_bytes()).hexdigest() == p["sha256"][fmt]
        if p["role"] == "mold":
            assert len(p["cast_transform"]) == 4 and p["pour"] in ("tray", "top-plate")


def test_fe_numbers_are_the_library_s_and_reproducible(fe_build, templates):
    """The manifest's FE numbers equal a fresh in-process run of the library (same design,
    same numbers: meshing and the eigen-solver's start vector are deterministic)."""
    from sponge_fab.solve import analyse

    out, _ = fe_build
    m = json.loads((out / "manifest.json").read_text())
    result, _ = analyse(load_design(templates / "fluidic2x1.yaml"), fidelity="coarse", mesh_check="off")
    assert m["fe"]["dofs"] == result.dofs
    assert [md["pcr_kpa"] for md in m["fe"]["modes"]] == pytest.approx(
        [md.pcr_kpa for md in result.modes], rel=1e-6
    )
    for cell, lib in zip(m["cells"], result.cells, strict=True):
        assert cell["fe"]["n"] == lib.n and cell["fe"]["n_mode1"] == lib.n_mode1
        assert cell["fe"]["share_mode1"] == pytest.approx(lib.share_mode1, abs=1e-3)


def test_every_part_carries_the_predictions(fe_build):
    out, _ = fe_build
    m = json.loads((out / "manifest.json").read_text())
    step = (out / "fluidic2x1_body.step").read_text(errors="replace")
    from sponge_fab.export import read_3mf_metadata

    for part in m["parts"]:
        meta = read_3mf_metadata(out / part["files"]["3mf"])
        cells = json.loads(meta["sf:cells"])
        assert {c["row"] for c in cells} == {0}
        assert all("analytical" in c and "fe" in c for c in cells), part["name"]
    from sponge_fab.export.step import read_step_cells

    assert read_step_cells(out / "fluidic2x1_body.step") == m["cells"]  # one JSON format everywhere
    assert "pcr_kpa" in step.replace("\n", "")  # the wrapped header holds the FE numbers


def test_meshes_are_volumes(fe_build, templates):
    out, _ = fe_build
    design = load_design(templates / "fluidic2x1.yaml")
    body = trimesh.load(out / "fluidic2x1_body.stl")
    assert body.is_volume and body.volume == pytest.approx(body_volume_mm3(design), rel=5e-3)
    for stl in out.glob("*.stl"):
        mesh = trimesh.load(stl)
        assert mesh.is_volume and mesh.volume > 0, stl.name


def test_report_holds_table_and_pictures(fe_build):
    out, _ = fe_build
    html = (out / "report.html").read_text()
    pictures = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", html)
    assert len(pictures) == 6 and all(len(p) > 2000 for p in pictures)
    for alt in (
        "body cut-away",
        "cell map",
        "FE mode 1",
        "mesh convergence",
        "design-space map",
        "mold parts, exploded",
    ):
        img = f"<img alt='{alt}' width='\\d+' height='\\d+' src='data:image/png;base64,"
        assert re.search(img, html), alt
    # opens offline: plotly.js is inlined, no script or stylesheet is fetched
    assert not re.search(r"<(script|link)[^>]+(src|href)=['\"]?https?:", html)
    for view in ("view-body", "view-molds", "view-modes"):
        assert f"id='{view}'" in html, view
    for heading in (
        "Cells",
        "Actuation sequence",
        "Finite-element check",
        "Design space",
        "Casting plan",
        "Checks",
        "Warnings",
    ):
        assert f"<h2>{heading}</h2>" in html
    m = json.loads((out / "manifest.json").read_text())
    for c in m["cells"]:
        assert f"<td>{c['analytical']['pcr_kpa']:.3f}</td>" in html
    assert "mix (g)" in html and "Mesh convergence" in html
    assert "an observed rate of convergence; that needs three" in html  # the FE stage gives 2 meshes


def test_no_fe_build_is_deterministic(tmp_path, templates, good_output):
    """Two builds in fresh processes give the same files: this one and the module's earlier one."""
    a, b = tmp_path / "a", good_output
    res = run_cli("build", templates / "gripper4x2.yaml", "-o", a, "--no-fe")
    assert res.returncode == 0, res.stderr
    for stl in a.glob("*.stl"):
        assert stl.read_bytes() == (b / stl.name).read_bytes(), stl.name
    ma = json.loads((a / "manifest.json").read_text())
    mb = json.loads((b / "manifest.json").read_text())
    assert ma["cells"] == mb["cells"] and ma["derived"] == mb["derived"]
    assert all("fe" not in c for c in ma["cells"]) and "fe" not in ma
    assert "skipped" in (a / "report.html").read_text()


BAD_INPUTS = {
    "malformed YAML": ("rows: [1, 2\n", "malformed YAML"),
    "wrong type": (None, "rows"),
    "missing key": (None, "missing required key 'L'"),
    "overlapping pores": (None, "overlap"),
    "inlet that does not fit": (None, "inlet.tube_od"),
}


def _bad_design(kind: str, templates: Path) -> str:
    data = yaml.safe_load((templates / "gripper4x2.yaml").read_text())
    if kind == "malformed YAML":
        return BAD_INPUTS[kind][0]
    if kind == "wrong type":
        data["rows"] = "two"
    elif kind == "missing key":
        del data["L"]
    elif kind == "overlapping pores":
        data["d"] = 21
    elif kind == "inlet that does not fit":
        data["inlet"]["tube_od"] = 40
    return yaml.safe_dump(data)


@pytest.fixture(scope="module")
def good_output(tmp_path_factory, templates):
    out = tmp_path_factory.mktemp("good") / "out"
    assert run_cli("build", templates / "gripper4x2.yaml", "-o", out, "--no-fe").returncode == 0
    return out


@pytest.mark.parametrize("kind", list(BAD_INPUTS))
def test_bad_input_one_line_exit_2_output_untouched(kind, tmp_path, templates, good_output):
    before = tree_digest(good_output)
    bad = tmp_path / "bad.yaml"
    bad.write_text(_bad_design(kind, templates))
    res = run_cli("build", bad, "-o", good_output, "--no-fe")
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert BAD_INPUTS[kind][1] in lines[0]
    assert tree_digest(good_output) == before


def test_output_folder_under_a_file_exit_2(tmp_path, templates):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    res = run_cli("build", templates / "gripper4x2.yaml", "-o", blocker / "out", "--no-fe")
    assert res.returncode == 2 and "is not a folder" in res.stderr  # refused before any work
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_failed_stage_keeps_previous_output(monkeypatch, templates, good_output):
    before = tree_digest(good_output)

    def broken(ctx):
        raise RuntimeError("solver diverged")

    stages = tuple((name, broken if name == "report" else fn) for name, fn in build_mod.STAGES)
    monkeypatch.setattr(build_mod, "STAGES", stages)
    with pytest.raises(StageError, match="stage 'report' failed: RuntimeError: solver diverged"):
        build(templates / "gripper4x2.yaml", good_output, BuildOptions(fe=False))
    assert tree_digest(good_output) == before
    assert not list(good_output.parent.glob(".*partial"))


@pytest.mark.parametrize(
    "option, value", [("--fidelity", "ultra"), ("--mesh-check", "up"), ("--walls", "loose")]
)
def test_bad_fe_option_refused(templates, tmp_path, option, value):
    res = run_cli("build", templates / "gripper4x2.yaml", "-o", tmp_path / "o", option, value)
    assert res.returncode == 2 and f"{option} = '{value}'" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()


def test_report_and_manifest_hold_the_tolerance_section(fe_build, templates):
    """Issue 15: the build report's fabrication-tolerance section, the same numbers as the
    tolerance Monte Carlo run directly (fixed seed) and as the manifest's ``tolerance``."""
    from sponge_fab.sweep.tolerance import tolerance_summary

    b = importlib.import_module("sponge_fab.build")
    out, _ = fe_build
    html = (out / "report.html").read_text()
    m = json.loads((out / "manifest.json").read_text())
    direct = tolerance_summary(
        load_design(templates / "fluidic2x1.yaml"), samples=b.TOLERANCE_SAMPLES, seed=0
    )
    assert m["tolerance"] == json.loads(json.dumps(direct.as_dict()))
    assert "<section id='tolerance'>" in html and direct.html_fragment() in html
    (w,) = m["tolerance"]["windows"]
    assert 0.0 <= w["p_open"] <= 1.0 and w["lower_group"] == 0 and w["upper_group"] == 1


def test_signed_percent_has_no_negative_zero():
    from sponge_fab.solve.uncertainty import signed_percent

    assert signed_percent(-0.00045) == "+0.0 %" and signed_percent(-0.0006) == "-0.1 %"
    assert signed_percent(0.1834) == "+18.3 %"


def test_report_and_manifest_hold_the_model_uncertainty(fe_build, templates):
    """Issue 12: the build (shell model only) reads the shell-solid difference off the stored h/R
    sweep at the design's wall thicknesses; the line is in the manifest's fe section and in the
    report, and it names the values the sweep gives there."""
    from sponge_fab.solve.uncertainty import model_uncertainty, shell_over_solid, signed_percent

    design = load_design(templates / "fluidic2x1.yaml")
    out, _ = fe_build
    m = json.loads((out / "manifest.json").read_text())
    line = m["fe"]["model_uncertainty"]
    assert line == model_uncertainty(design)
    hs = sorted({h for row in design.h for h in row})
    for h in (hs[0], hs[-1]):
        ratio, _ = shell_over_solid(h / design.R)
        assert f"{signed_percent(ratio - 1)} at h/R = {h / design.R:.3f}" in line
    html = (out / "report.html").read_text()
    assert "Model uncertainty (from the h/R sweep" in html


@pytest.mark.slow
def test_build_nonlinear_adds_the_inflation_and_the_onsets(tmp_path, templates):
    """build --nonlinear on one short walled cell with an object in its pore: the path's files in
    inflate/, its pcr and the cell's contact onset in the manifest, a section with both pictures in
    the report, and the checks."""
    text = (templates / "paper_L36.yaml").read_text()
    text = text.replace("rows: 4", "rows: 1").replace("cols: 4", "cols: 1").replace("L: 36 ", "L: 12 ")
    design_file = tmp_path / "short.yaml"
    design_file.write_text(text + "actuation: {object_diameter: 17}\n")
    out = tmp_path / "out"
    result = build(design_file, out, BuildOptions(fe=False, nonlinear=True))
    for name in ("pv.csv", "pv.png", "pores.csv", "pores.png", "inflate.json", "pv_states.pvd"):
        assert (out / "inflate" / name).is_file(), name
    m = result.manifest
    assert m["build"]["options"]["nonlinear"] is True
    assert m["nonlinear"]["supports"] == "side walls fixed" and m["nonlinear"]["folder"] == "inflate"
    (cell,) = m["cells"]
    onset = cell["nonlinear"]["contact_kpa"]
    data = json.loads((out / "inflate" / "inflate.json").read_text())
    assert cell["nonlinear"]["object_diameter_mm"] == 17 and onset == data["cells"][0]["contact_kpa"]
    assert onset is not None and 0 < onset < max(s["p_kpa"] for s in data["steps"])
    names = {c.name: c for c in result.checks}
    assert names["nonlinear: the inflation path reached its end"].status == "pass"
    # this short walled cell stiffens: at the build's path end (twice the linear volume at the
    # analytical pcr) it has not buckled yet; that is a warning that says so, never a silent pass
    pcr_check = names["nonlinear: pcr read from the path"]
    assert (pcr_check.status == "pass") == (m["nonlinear"]["pcr_kpa"] is not None)
    if m["nonlinear"]["pcr_kpa"] is None:
        assert (
            "ends before buckling" in pcr_check.detail
            and "sponge-fab inflate --to-volume" in pcr_check.detail
        )
    from sponge_fab.report.advice import RULES

    for warning in (w for w in result.warnings if "nonlinear" in w or "onset" in w):
        assert any(p.search(warning) for p, _ in RULES), warning  # plain advice, not the fallback
    html = (out / "report.html").read_text()
    assert "<h2>Nonlinear inflation</h2>" in html and "pore widths against pressure" in html
    assert f"{onset:.3f}" in html
    assert f", whose own pattern is {data['imperfection']['pattern']}." in html  # the seed's lobes


def test_the_checks_table_gives_each_value_its_unit(good_output):
    """Issue 39 (10): the checks table printed "154" with no unit and values like "-2.23e-15"."""
    import html as html_lib
    import re

    from sponge_fab.build import _mm3

    assert _mm3(-2.23e-15) == "0 mm³" and _mm3(154.2) == "154 mm³" and _mm3(2.77e5) == "277.0 cm³"
    page = (good_output / "report.html").read_text()
    table = page[page.index("<th>check</th>") :]
    table = table[: table.index("</table>")]
    rows = dict(re.findall(r"<tr><td>(.*?)</td>.*?<td class='text'>(.*?)</td></tr>", table))
    details = {html_lib.unescape(k): html_lib.unescape(v) for k, v in rows.items()}
    assert "cm³" in details["molds: every part is a closed volume"]
    assert "mm³" in details["molds: registration keys locate the halves (overlap when shifted)"]
    assert "%" in details["molds: space enclosed per pour equals the body region"]
    assert not any(re.search(r"\de[+-]\d", v) for v in details.values()), details


def test_the_summary_table_cuts_no_header_at_100_columns(templates, tmp_path, monkeypatch):
    """Issue 39 (10): a header read "analytic… n" in a 100-column terminal."""
    import io

    from rich.console import Console
    from typer.testing import CliRunner

    import sponge_fab.cli.build as build_cli
    from sponge_fab.cli import app

    page = io.StringIO()
    narrow = Console(file=page, width=100, force_terminal=True, color_system=None)
    monkeypatch.setattr(build_cli, "console", narrow)
    res = CliRunner().invoke(
        app, ["build", str(templates / "fluidic2x1.yaml"), "--no-fe", "-o", str(tmp_path / "o")]
    )
    assert res.exit_code == 0, res.stderr
    text = page.getvalue()
    assert "analytical" in text and "…" not in text, text
    assert max(len(line) for line in text.splitlines()) <= 100
