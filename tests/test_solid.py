"""Solid FE model and the CalculiX / Abaqus decks: closed forms, no locking, the deck against ccx.

The FE runs are slow (``python3 -m pytest tests/test_solid.py -m slow``); the fast tests check
the refusals and the ``.dat`` reader.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import meshio
import ngsolve as ngs
import pytest
from netgen import occ
from netgen.occ import OCCGeometry
from typer.testing import CliRunner

from sponge_fab.cli import app
from sponge_fab.design import load_design
from sponge_fab.errors import DesignError
from sponge_fab.export.fe_deck import NU_DECK, build_deck, read_factors, write_deck
from sponge_fab.mesh.solid import SolidMesh, mesh_body
from sponge_fab.solve import analyse
from sponge_fab.solve.result import FEMode, FEResult
from sponge_fab.solve.solid import solid_space, solve_solid_buckling
from sponge_fab.solve.uncertainty import model_uncertainty, shell_over_solid

R, H, E, NU = 10.0, 1.5, 0.234, 0.49995

DAT = """
     B U C K L I N G   F A C T O R   O U T P U T

 MODE NO       BUCKLING
                FACTOR

      1   0.1122376E+01
      2   0.1126084E+01
"""


def test_read_factors():
    assert read_factors(DAT) == [1.122376, 1.126084]


@pytest.mark.parametrize("args", [["--format", "nastran"], ["--elements", "beam"]])
def test_export_fe_refuses_unknown_options(tmp_path, templates, args):
    out = tmp_path / "deck"
    res = CliRunner().invoke(app, ["export-fe", str(templates / "paper_L36.yaml"), "-o", str(out), *args])
    assert res.exit_code == 2, res.output
    assert "must be one of" in res.output and not out.exists()


def test_export_fe_refuses_foreign_folder(tmp_path, templates):
    (tmp_path / "notes.txt").write_text("mine")
    res = CliRunner().invoke(app, ["export-fe", str(templates / "paper_L36.yaml"), "-o", str(tmp_path)])
    assert res.exit_code == 2 and "not empty" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_analyse_refuses_unknown_model_and_load(templates):
    design = load_design(templates / "paper_L36.yaml")
    with pytest.raises(DesignError, match="--model"):
        analyse(design, model="beam")
    with pytest.raises(DesignError, match="--load"):
        analyse(design, model="solid", load="wind")


def solid_tube(h: float, maxh: float, nu: float = NU, e: float = E, order: int = 3, follower: bool = True):
    """A tube (mid radius R, wall h, length 20) with u_z = 0 at both ends (plane strain), external
    pressure on its outer face, a weak spring on the inner face (removes the in-plane rigid
    motion): its n = 2 pressure is the ring's. Returns (pcr MPa list, dofs)."""
    tube = occ.Cylinder(occ.Pnt(0, 0, 0), occ.Z, r=R + h / 2, h=20.0) - occ.Cylinder(
        occ.Pnt(0, 0, -1), occ.Z, r=R - h / 2, h=22.0
    )
    for f in tube.faces:
        (x0, _, z0), (x1, _, z1) = f.bounding_box
        f.name = "end" if abs(z1 - z0) < 1e-6 else ("cyl_0_0" if (x1 - x0) / 2 > R else "pore_0_0")
    mesh = ngs.Mesh(OCCGeometry(tube).GenerateMesh(maxh=maxh))
    mesh.Curve(order)
    body = SolidMesh(mesh, None, order, {}, 0.0)
    space = solid_space(body, e, nu, fixed=None, fixed_z="end", spring=("pore_0_0", 1e-8))
    sol = solve_solid_buckling(space, 4, follower=follower)
    return [float(p) for p in sol.pcr_mpa], sol.ndof


@pytest.mark.slow
def test_solid_tube_ring_limit_and_convergence(report):
    """Follower pressure: ring limit 3D/R^3 (thin), the thick wall (h/R = 0.15) a few % lower;
    the mesh is converged at maxh = 2 h (P3)."""
    d = E * H**3 / (12 * (1 - NU**2))
    ring = 3 * d / R**3
    coarse, n1 = solid_tube(H, 3.0)
    fine, n2 = solid_tube(H, 1.5)
    report(
        f"solid tube h/R = 0.15, follower: {1000 * coarse[0]:.4f} kPa ({n1} dofs), "
        f"{1000 * fine[0]:.4f} kPa ({n2} dofs); ring 3D/R^3 = {1000 * ring:.4f} kPa"
    )
    assert abs(coarse[0] - fine[0]) / fine[0] < 0.005
    assert 0.93 < fine[0] / ring < 1.0  # the pressure acts on R + h/2: a little below the thin ring
    assert coarse[0] == pytest.approx(coarse[1], rel=0.01)  # the n = 2 pair (two orientations)


@pytest.mark.slow
def test_solid_does_not_lock(report):
    """nu = 0.49995 against the same wall modulus E/(1 - nu^2) at nu = 0.45: a locking element
    would be far stiffer at 0.49995; the mixed P3/P1 element agrees within 2 %."""
    near, _ = solid_tube(H, 3.0)
    e_eq = E * (1 - NU_DECK**2) / (1 - NU**2)
    ref, _ = solid_tube(H, 3.0, nu=NU_DECK, e=e_eq)
    report(
        f"solid tube, nu = {NU}: {1000 * near[0]:.4f} kPa; nu = {NU_DECK} (same E/(1-nu^2)): "
        f"{1000 * ref[0]:.4f} kPa"
    )
    assert near[0] == pytest.approx(ref[0], rel=0.02)


def _ccx_or_skip() -> str:
    exe = shutil.which("ccx")
    if exe is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI: CalculiX (ccx) is not installed; .ci/run installs calculix-ccx")
        pytest.skip("CalculiX (ccx) not installed: apt-get install calculix-ccx")
    return exe


def _run_ccx(exe: str, cwd, threads: int = 2, timeout: float = 1800) -> str:
    """Run ``ccx -i buckle`` in ``cwd``; returns ``buckle.dat``'s text."""
    subprocess.run(
        [exe, "-i", "buckle"],
        cwd=cwd,
        check=True,
        capture_output=True,
        timeout=timeout,
        env={**os.environ, "OMP_NUM_THREADS": str(threads)},
    )
    return (cwd / "buckle.dat").read_text()


@pytest.mark.slow
def test_calculix_deck_matches_ngsolve(tmp_path, templates, report):
    """The exported periodic deck, run by ccx, against NGSolve on the same mesh, element order
    (quadratic displacement) and card (dead load): the deck is what the solid model solves."""
    exe = _ccx_or_skip()
    design = load_design(templates / "paper_L36.yaml")
    deck = build_deck(design, "coarse", periodic=True)
    write_deck(deck, tmp_path / "buckle.inp", "calculix")
    factors = read_factors(_run_ccx(exe, tmp_path))
    assert factors, "no buckling factors in buckle.dat"
    pcr_ccx = factors[0] * deck.p_ref_mpa
    body = mesh_body(design, "coarse", periodic=True, order=2)
    e_eq = design.material.E_mpa * (1 - NU_DECK**2) / (1 - design.material.nu**2)
    space = solid_space(body, e_eq, NU_DECK, periodic=True, p_order=1)  # = pure P2 displacement
    same = solve_solid_buckling(space, 2, follower=False).pcr_mpa[0]
    report(
        f"CalculiX C3D10 periodic L36 coarse: factor {factors[0]:.4f} x {1000 * deck.p_ref_mpa:.4f} kPa = "
        f"{1000 * pcr_ccx:.4f} kPa; NGSolve P2, same mesh and card: {1000 * same:.4f} kPa "
        f"({100 * (pcr_ccx / same - 1):+.2f} %)"
    )
    assert pcr_ccx == pytest.approx(same, rel=0.03)


def _result(model: str, pcr: float) -> FEResult:
    mode = FEMode(pcr, "three-lobe", 3, ((0, 0),))
    return FEResult("x", model, "periodic 2x2", "coarse", 10, (mode,), (), {}, load="follower")


def test_model_uncertainty_line(templates):
    design = load_design(templates / "paper_L36.yaml")
    measured = model_uncertainty(design, _result("shell", 0.9), _result("solid", 1.0))
    assert "measured on this design" in measured and "-10.0 %" in measured
    swept = model_uncertainty(design)
    ratio, inside = shell_over_solid(0.15)
    assert inside and f"{100 * (ratio - 1):+.1f} %" in swept
    assert "outside" in model_uncertainty(design.model_copy(update={"h": ((5.0,) * 4,) * 4}))


@pytest.mark.slow  # a solid FE solve through the CLI: 12-23 s
def test_validate_solid_cli(tmp_path, report):
    """validate --model solid on a 1 x 2 array (about 20 s): the shell's engine and files, model and
    load in the JSON. The first window's shift is proved below mode 1 (a Cholesky factorisation),
    every cell takes pcr and n from one mode, and the refinement ran one mode at the next mesh."""
    src = tmp_path / "small.yaml"
    src.write_text(
        "name: small1x2\nmaterial: elite-double-8\nrows: 1\ncols: 2\nd: 30\nR: 10\nL: 36\n"
        "t: 3\na: 3\nh: 1.5\n"
    )
    out = tmp_path / "fe"
    res = CliRunner().invoke(
        app,
        [
            "validate",
            str(src),
            "-o",
            str(out),
            "--model",
            "solid",
            "--fidelity",
            "coarse",
            "--load",
            "dead",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    data = json.loads((out / "fe_result.json").read_text())
    assert data["model"] == "solid" and data["load"] == "dead" and len(data["cells"]) == 2
    assert all(c["pcr_kpa"] is not None for c in data["cells"])
    modes = data["modes"]
    for c in data["cells"]:
        mode = modes[c["mode"] - 1]
        assert c["pcr_kpa"] == mode["pcr_kpa"] and [c["row"], c["col"]] in mode["cells"]
    first = data["windows"][0]
    assert first["shift_kpa"] < data["pcr_kpa"] and data["timings_s"]["cholesky_shifts"] > 0
    conv = data["convergence"]
    # the solid's coarse level has no coarser one: the mesh check solves the next finer level
    assert conv["evidence"] == "finer" and [m["fidelity"] for m in conv["levels"]] == ["coarse", "default"]
    assert conv["levels"][1]["dofs"] > data["dofs"] and abs(conv["change"]) < 0.01
    mesh = meshio.read(out / "fe_modes.vtu")
    assert "tetra" in mesh.cells_dict and any(k.startswith("mode_1_") for k in mesh.point_data)
    assert (out / "fe_mode1.png").stat().st_size > 0 and (out / "fe_convergence.png").exists()
    report(
        f"validate --model solid 1x2 L36 coarse dead: {data['pcr_kpa']:.4f} kPa, {data['dofs']} dofs, "
        f"convergence {100 * conv['change']:+.2f} % to the default mesh"
    )
