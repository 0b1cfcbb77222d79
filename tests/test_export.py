"""Exported files are volumes of the designed size, carry the metadata, and are written all or
nothing; the manifest says exactly what is in the folder."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest
import trimesh
import yaml
from typer.testing import CliRunner

import sponge_fab.export.body as body_stage
from sponge_fab.analytical import predict
from sponge_fab.cli.app import app
from sponge_fab.design import design_from_dict, load_design
from sponge_fab.errors import DesignError, StageError
from sponge_fab.export import (
    MANIFEST_NAME,
    Manifest,
    Metadata,
    Part,
    atomic_output_dir,
    check_mesh,
    export_body,
    read_3mf_metadata,
    read_manifest,
    read_mesh,
    read_step,
    read_step_cells,
    read_step_face_names,
    sha256_file,
    write_body,
    write_part,
)
from sponge_fab.geometry import body_bounds, body_volume_mm3, cavity_volume_mm3, derived

ROOT = Path(__file__).resolve().parents[1]
CHECKERBOARD = yaml.safe_load((Path(__file__).parent / "data" / "checker3x3.yaml").read_text())
CELL_DATA = {(0, 0): {"pcr_kpa": 0.93, "n": 2}, (1, 3): {"pcr_kpa": 3.39, "n": 3}}


@pytest.fixture(scope="module")
def gripper(templates):
    return load_design(templates / "gripper4x2.yaml")


@pytest.fixture(scope="module")
def out(gripper, tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "gripper"
    export_body(gripper, out, cell_data=CELL_DATA)
    return out


def test_folder_holds_exactly_the_manifest_and_its_files(out):
    man = read_manifest(out)
    (part,) = man["parts"]
    assert part["name"] == "gripper4x2_body" and part["role"] == "body"
    assert set(part["files"]) == {"stl", "step", "3mf"}
    listed = {MANIFEST_NAME, *part["files"].values()}
    assert {p.name for p in out.iterdir()} == listed
    for fmt, rel in part["files"].items():
        assert not Path(rel).is_absolute()
        assert part["sha256"][fmt] == sha256_file(out / rel)


def test_manifest_design_and_derived(out, gripper):
    man = read_manifest(out)
    assert man["design"] == json.loads(gripper.model_dump_json())
    d = man["derived"]
    assert d == pytest.approx(derived(gripper))
    assert d["body_volume_mm3"] == pytest.approx(body_volume_mm3(gripper))
    assert d["cavity_volume_mm3"] == pytest.approx(cavity_volume_mm3(gripper))
    assert d["elastomer_mass_g"] == pytest.approx(body_volume_mm3(gripper) * 1.05e-3)
    assert d["porosity"] == pytest.approx(np.pi * 10**2 / 30**2)
    assert d["R_over_L"] == pytest.approx(10 / 35)
    assert (d["h_over_R_min"], d["h_over_R_max"]) == pytest.approx((0.15, 0.25))
    assert d["d_over_R"] == pytest.approx(3.0)
    cells = {(c["row"], c["col"]): c for c in man["cells"]}
    assert len(cells) == 8 and cells[(1, 2)]["h_mm"] == 2.5 and cells[(0, 2)]["h_mm"] == 1.5
    assert cells[(0, 0)]["pcr_kpa"] == 0.93 and cells[(1, 3)]["n"] == 3


@pytest.mark.parametrize("fmt", ["stl", "3mf"])
def test_mesh_files_round_trip(out, gripper, fmt, report):
    mesh = read_mesh(out / f"gripper4x2_body.{fmt}")
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    rel = mesh.volume / body_volume_mm3(gripper) - 1
    report(f"gripper4x2 {fmt} read back: volume {100 * rel:+.4f} % from the closed form")
    assert abs(rel) < 0.005
    lo, hi = body_bounds(gripper)
    assert mesh.bounds.ravel().tolist() == pytest.approx([*lo, *hi], abs=1e-4)


def test_stl_and_3mf_agree(out):
    stl = read_mesh(out / "gripper4x2_body.stl")
    three = read_mesh(out / "gripper4x2_body.3mf")
    assert three.volume == pytest.approx(stl.volume, rel=1e-6)
    assert len(three.faces) == len(stl.faces)


def test_step_round_trip_is_one_valid_solid(out, gripper):
    shape = read_step(out / "gripper4x2_body.step")
    (solid,) = shape.Solids()
    assert solid.isValid()
    assert solid.Volume() == pytest.approx(body_volume_mm3(gripper), rel=1e-7)


@pytest.mark.parametrize("name", ["paper_L25", "paper_L36", "paper_L46", "fluidic2x1", "checkerboard"])
def test_every_template_round_trips_through_step_and_3mf(templates, name, tmp_path):
    design = (
        design_from_dict(CHECKERBOARD) if name == "checkerboard" else load_design(templates / f"{name}.yaml")
    )
    export_body(design, tmp_path / "o", formats=("step", "3mf"))
    (solid,) = read_step(tmp_path / "o" / f"{design.name}_body.step").Solids()
    assert solid.isValid()
    assert solid.Volume() == pytest.approx(body_volume_mm3(design), rel=1e-7)
    mesh = read_mesh(tmp_path / "o" / f"{design.name}_body.3mf")
    assert mesh.is_volume and abs(mesh.volume / body_volume_mm3(design) - 1) < 0.005


def test_step_names_and_metadata(out, gripper):
    text = (out / "gripper4x2_body.step").read_text()
    assert "AUTOMOTIVE_DESIGN" in text  # AP214
    assert "PRODUCT('gripper4x2_body'" in text
    for cell in gripper.cells:
        assert f"ADVANCED_FACE('pore_r{cell.row}_c{cell.col}'" in text
        assert f"ADVANCED_FACE('shell_r{cell.row}_c{cell.col}'" in text
    assert "ADVANCED_FACE(''" not in text  # every face carries a name
    header = text.split("ENDSEC;")[0]
    assert "design gripper4x2" in header
    cells = {(c["row"], c["col"]): c for c in read_step_cells(out / "gripper4x2_body.step")}
    assert cells[(0, 0)] == {"row": 0, "col": 0, "h_mm": 1.5, "n": 2, "pcr_kpa": 0.93}
    assert cells[(1, 1)]["h_mm"] == 2.5 and len(cells) == len(gripper.cells)
    assert "None" not in header and "True" not in header  # JSON, not Python reprs


def test_step_face_names_read_back(out, gripper):
    names = read_step_face_names(out / "gripper4x2_body.step")
    want = {f"{kind}_r{c.row}_c{c.col}" for c in gripper.cells for kind in ("pore", "shell")}
    assert want | {"cavity", "outside", "inlet"} == set(names)
    assert all(len(names[n]) == 1 for n in want)
    total = sum(len(v) for v in names.values())
    assert total == len(read_step(out / "gripper4x2_body.step").Faces())  # every face has one name


def test_readme_step_face_name_snippet_runs(out, gripper):
    """README "STEP face names" shows plain OCP code for a user's own script: it must work."""
    text = (ROOT / "README.md").read_text()
    snippet = text.split("<!-- step-face-names -->")[1].split("```python")[1].split("```")[0]
    scope = {"STEP_FILE": str(out / "gripper4x2_body.step")}
    exec(compile(snippet, "README.md", "exec"), scope)  # noqa: S102 - the README's own example
    assert set(scope["names"]) >= {"cavity", "outside", "inlet", "pore_r0_c0", "shell_r1_c3"}


def test_step_header_is_ascii_whatever_the_description(gripper, tmp_path):
    design = gripper.model_copy(update={"description": "Grïp × 2 'quoted'"})
    export_body(design, tmp_path / "o", formats=("step",))
    data = (tmp_path / "o" / "gripper4x2_body.step").read_bytes()
    assert data.isascii()
    assert b"Grip ? 2 quoted" in data
    assert read_step(tmp_path / "o" / "gripper4x2_body.step").isValid()


def test_3mf_metadata(out):
    meta = read_3mf_metadata(out / "gripper4x2_body.3mf")
    assert meta["Title"] == "gripper4x2" and meta["sf:role"] == "body"
    cells = {(c["row"], c["col"]): c for c in json.loads(meta["sf:cells"])}
    assert cells[(1, 0)]["h_mm"] == 2.5 and cells[(0, 0)]["pcr_kpa"] == 0.93


def test_stl_header_names_the_design(out):
    assert (out / "gripper4x2_body.stl").read_bytes()[:80].startswith(b"sponge-fab ")


def test_same_design_gives_identical_files_in_a_fresh_process(out, tmp_path):
    again = tmp_path / "again"
    code = (
        "from sponge_fab.design import load_design; from sponge_fab.export import export_body; "
        f"export_body(load_design('templates/gripper4x2.yaml'), {str(again)!r}, "
        f"cell_data={CELL_DATA!r})"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
    for name in ("gripper4x2_body.stl", "gripper4x2_body.3mf", "gripper4x2_body.step", MANIFEST_NAME):
        assert sha256_file(again / name) == sha256_file(out / name), name


def test_a_later_stage_adds_its_parts_and_predictions(gripper, tmp_path):
    """The hook the molds, FE and build stages use: more parts and per-cell data, one manifest."""
    box = Part(
        "gripper4x2_block",
        "mold_top",
        trimesh.creation.box((10, 20, 30)),
        6000.0,
        cq.Solid.makeBox(10, 20, 30, cq.Vector(-5, -10, -15)),
        shells=1,
    )
    manifest = Manifest.for_design(gripper)
    with atomic_output_dir(tmp_path / "o") as tmp:
        write_body(gripper, tmp, manifest, formats=("stl",))
        manifest.add_cell_data({(0, 1): {"pcr_kpa_fe": 1.01}})
        manifest.add_part(write_part(box, tmp, manifest.metadata, formats=("stl", "step")))
        manifest.add_derived({"pcr_min_kpa": 0.93})
        with pytest.raises(ValueError, match="already"):
            manifest.add_part(write_part(box, tmp, manifest.metadata, formats=("stl",)))
        manifest.write(tmp)
    man = read_manifest(tmp_path / "o")
    assert [p["role"] for p in man["parts"]] == ["body", "mold_top"]
    assert set(man["parts"][1]["files"]) == {"stl", "step"}
    assert man["parts"][1]["volume_mm3"]["step"] == pytest.approx(6000.0)
    assert man["derived"]["pcr_min_kpa"] == 0.93
    assert {(c["row"], c["col"]): c for c in man["cells"]}[(0, 1)]["pcr_kpa_fe"] == 1.01
    step_cells = {(c["row"], c["col"]): c for c in read_step_cells(tmp_path / "o" / "gripper4x2_block.step")}
    assert step_cells[(0, 1)] == {"row": 0, "col": 1, "h_mm": 1.5, "pcr_kpa_fe": 1.01}


def test_a_part_of_the_wrong_volume_is_never_written(tmp_path):
    box = Part("box", "mold_top", trimesh.creation.box((10, 20, 30)), 6100.0)
    with (
        pytest.raises(StageError, match="differs from the expected"),
        atomic_output_dir(tmp_path / "o") as tmp,
    ):
        write_part(box, tmp, Metadata("x"))
    assert list(tmp_path.iterdir()) == []


# -- checks -----------------------------------------------------------------------------------


def _box() -> trimesh.Trimesh:
    return trimesh.creation.box((10, 20, 30))


def test_check_mesh_accepts_a_box():
    assert check_mesh(_box(), 6000.0, "box").volume_mm3 == pytest.approx(6000.0)


@pytest.mark.parametrize("damage", ["hole", "inside_out", "flipped_face", "wrong_volume", "two"])
def test_check_mesh_refuses_bad_meshes(damage):
    mesh, expected, shells = _box(), 6000.0, None
    if damage == "hole":
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[1:], process=False)
    elif damage == "inside_out":
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[:, ::-1], process=False)
    elif damage == "flipped_face":
        faces = mesh.faces.copy()
        faces[0] = faces[0][::-1]
        mesh = trimesh.Trimesh(mesh.vertices, faces, process=False)
    elif damage == "wrong_volume":
        expected = 6000.0 * 1.01
    else:
        mesh = trimesh.util.concatenate([mesh, _box().apply_translation((50, 0, 0))])
        expected, shells = 12000.0, 1
    with pytest.raises(StageError):
        check_mesh(mesh, expected, "box", shells=shells)


# -- all or nothing ---------------------------------------------------------------------------


def _snapshot(folder: Path) -> dict[str, str]:
    return {p.name: sha256_file(p) for p in sorted(folder.iterdir())}


def test_failure_leaves_an_earlier_output_untouched(out, gripper, tmp_path, monkeypatch):
    target = tmp_path / "out"
    export_body(gripper, target)
    before = _snapshot(target)

    def broken(*args, **kwargs):
        raise StageError("simulated failure while writing")

    monkeypatch.setattr(body_stage, "write_part", broken)
    with pytest.raises(StageError):
        export_body(gripper, target)
    assert _snapshot(target) == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temp folder left behind


def _write_manifest(folder: Path) -> None:
    files = [{"path": p.name, "sha256": sha256_file(p)} for p in sorted(folder.iterdir())]
    (folder / MANIFEST_NAME).write_text(json.dumps({"schema": "sponge-fab/manifest/1", "files": files}))


def test_atomic_dir_replaces_on_success(tmp_path):
    target = tmp_path / "o"
    with atomic_output_dir(target) as tmp:
        (tmp / "a.txt").write_text("first")
        _write_manifest(tmp)
        assert not target.exists()
    with atomic_output_dir(target) as tmp:
        _write_manifest(tmp)
    assert sorted(p.name for p in target.iterdir()) == [MANIFEST_NAME]
    assert [p.name for p in tmp_path.iterdir()] == ["o"]


def test_atomic_dir_refuses_a_foreign_folder_or_a_file(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("precious")
    (tmp_path / "f").write_text("x")
    for target in (tmp_path / "mine", tmp_path / "f"):
        with pytest.raises(DesignError), atomic_output_dir(target):
            pytest.fail("must refuse before yielding")
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "precious"


def test_atomic_dir_turns_os_errors_into_one_line_errors(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(DesignError, match="is not a folder"), atomic_output_dir(tmp_path / "f" / "o"):
        pytest.fail("must refuse before yielding")
    with (
        pytest.raises(StageError, match="writing the output failed"),
        atomic_output_dir(tmp_path / "o") as tmp,
    ):
        (tmp / "sub" / "x").write_text("no such folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


# -- the command ------------------------------------------------------------------------------


def test_body_command(tmp_path, templates):
    res = CliRunner().invoke(app, ["body", str(templates / "fluidic2x1.yaml"), "-o", str(tmp_path / "b")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "b" / "fluidic2x1_body.step").is_file()
    man = read_manifest(tmp_path / "b")
    assert man["parts"][0]["role"] == "body"
    # the analytical predictions ride along as per-cell metadata
    expected = {(p.row, p.col): p for p in predict(load_design(templates / "fluidic2x1.yaml"))}
    for cell in man["cells"]:
        pred = expected[(cell["row"], cell["col"])]
        assert cell["pcr_kpa_analytical"] == pytest.approx(pred.pcr_kpa, rel=1e-6)
        assert cell["n_analytical"] == pred.buckling.n
    assert read_step_cells(tmp_path / "b" / "fluidic2x1_body.step") == man["cells"]


def test_body_command_refuses_bad_input_with_one_line(tmp_path, templates, monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("geometry must not run for a bad design")

    monkeypatch.setattr(body_stage, "body_mesh", forbidden)
    monkeypatch.setattr(body_stage, "body_solid", forbidden)
    bad = tmp_path / "bad.yaml"
    text = (templates / "gripper4x2.yaml").read_text().replace("R: 10", "R: 14")
    bad.write_text(text)
    res = CliRunner().invoke(app, ["body", str(bad), "-o", str(tmp_path / "b")])
    assert res.exit_code == 2
    assert "Traceback" not in res.output and "overlap" in res.output
    assert not (tmp_path / "b").exists()
