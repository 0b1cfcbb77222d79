"""The shell buckling deck (``export-fe --elements shell``): its structure against the shell model's
mesh, the element order and orientation, the load sign, and ccx against the NGSolve shell.

The ccx runs take a few seconds (fast suite; skipped with a message where ``ccx`` is missing, a
failure in CI); the comparison with the solid model is slow (``-m slow``).
"""

from __future__ import annotations

import json
import math
import re

import ngsolve as ngs
import numpy as np
import pytest
from typer.testing import CliRunner

from sponge_fab.cli import app
from sponge_fab.design import design_from_dict
from sponge_fab.export.fe_deck import read_factors
from sponge_fab.export.fe_shell_deck import (
    NU_SHELL_DECK,
    build_shell_deck,
    element_normals,
    write_shell_deck,
)
from sponge_fab.mesh import cavity_surface, maxh_for, mesh_surface
from sponge_fab.solve import analyse
from sponge_fab.solve.modes import cell_modes
from tests.test_fe import SMALL
from tests.test_solid import _ccx_or_skip, _run_ccx

DESIGN = design_from_dict(SMALL)  # 1 x 2, L36, h 1.5, plates and walls 3 mm


@pytest.fixture(scope="module")
def deck():
    return build_shell_deck(DESIGN, "coarse")


# Dunavant's 6-point rule, exact to degree 4 on the reference triangle (weights sum to 1)
_A, _B = 0.445948490915965, 0.091576213509771
_QP = np.array([(_A, _A), (1 - 2 * _A, _A), (_A, 1 - 2 * _A), (_B, _B), (1 - 2 * _B, _B), (_B, 1 - 2 * _B)])
_QW = np.array([0.223381589678011] * 3 + [0.109951743655322] * 3) / 2


def enclosed_volume(nodes: np.ndarray, elements: np.ndarray) -> float:
    """(1/3) sum of x.n dA over the isoparametric 6-node triangles (corners 1-3, midsides of edges
    1-2, 2-3, 3-1), n = dx/dxi x dx/deta: the enclosed volume when the normals point outwards. The
    integrand is a degree-4 polynomial, so the quadrature is exact for the quadratic surface."""
    x = nodes[elements]  # (n, 6, 3)
    total = 0.0
    for (xi, eta), w in zip(_QP, _QW, strict=True):
        l1, l2, l3 = 1 - xi - eta, xi, eta
        shape = np.array(
            [l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), l3 * (2 * l3 - 1), 4 * l1 * l2, 4 * l2 * l3, 4 * l3 * l1]
        )
        d_xi = np.array([1 - 4 * l1, 4 * l2 - 1, 0, 4 * (l1 - l2), 4 * l3, -4 * l3])
        d_eta = np.array([1 - 4 * l1, 0, 4 * l3 - 1, -4 * l2, 4 * l2, 4 * (l1 - l3)])
        pos, t1, t2 = (np.einsum("k,nkd->nd", f, x) for f in (shape, d_xi, d_eta))
        total += w * np.einsum("nd,nd->", pos, np.cross(t1, t2)) / 3
    return float(total)


def test_shell_deck_is_the_shell_models_mesh(deck):
    """Same triangles as the NGSolve shell mesh (mesh_surface at the model's sizes), second order,
    every node used, one section set per region with the region's thickness, the shell model's
    face normals (which point out of the cavity, next test)."""
    surface = cavity_surface(DESIGN)
    shell = mesh_surface(surface, maxh_for(surface, DESIGN.R, "coarse"), 2)
    ngmesh = shell.mesh.ngmesh
    assert len(deck.elements) == len(ngmesh.Elements2D())
    corners = np.array([p.p for p in ngmesh.Points()])
    assert np.allclose(deck.nodes[: len(corners)], corners)  # the shell mesh's vertices come first
    assert deck.elements.shape[1] == 6
    assert np.array_equal(np.unique(deck.elements), np.arange(len(deck.nodes)))
    assert deck.sections == [
        "CELL_0_0",
        "CELL_0_1",
        "PLATE_BOTTOM",
        "PLATE_TOP",
        "WALL_XMAX",
        "WALL_XMIN",
        "WALL_YMAX",
        "WALL_YMIN",
    ]
    section_ids = sorted(e for name in deck.sections for e in deck.elsets[name])
    assert section_ids == list(range(len(deck.elements)))  # each element in exactly one section
    assert sorted(deck.elsets["WALLS"]) == sorted(
        e for n in deck.sections if n[:5] == "WALL_" for e in deck.elsets[n]
    )
    assert deck.thickness_mm == {
        **{f"CELL_0_{j}": 1.5 for j in range(2)},
        "PLATE_BOTTOM": 3.0,
        "PLATE_TOP": 3.0,
        **{f"WALL_{s}": 3.0 for s in ("XMIN", "XMAX", "YMIN", "YMAX")},
    }
    walls = set(deck.elements[deck.elsets["WALLS"]].ravel())
    assert set(deck.nsets["SUPPORTS"]) == walls
    # the deck's element normals are the shell model's (NGSolve's face normal, per element)
    fes = ngs.SurfaceL2(shell.mesh, order=0)
    normal = []
    for k in range(3):
        form = ngs.LinearForm(fes)
        form += ngs.specialcf.normal(3)[k] * fes.TestFunction() * ngs.ds
        form.Assemble()
        normal.append(form.vec.FV().NumPy().copy())
    assert (np.einsum("ij,ji->i", element_normals(deck), np.array(normal)) > 0).all()


def test_shell_deck_node_order_and_normals(deck):
    """Midside nodes 4, 5, 6 sit on edges 1-2, 2-3, 3-1 (off the chord midpoint by at most the
    sagitta of a circle of radius R, on the cylinder for cylinder elements), and the normals point
    out of the cavity: the closed, outward-wound surface encloses the mid-surface cavity's volume
    (divergence theorem, sum of x.n dA / 3)."""
    x = deck.nodes
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        chord = 0.5 * (x[deck.elements[:, a]] + x[deck.elements[:, b]])
        edge = np.linalg.norm(x[deck.elements[:, a]] - x[deck.elements[:, b]], axis=1)
        gap = np.linalg.norm(x[deck.elements[:, 3 + k]] - chord, axis=1)
        sagitta = DESIGN.R - np.sqrt(DESIGN.R**2 - edge**2 / 4)  # of a chord of a circle of radius R
        assert (gap <= 1.001 * sagitta + 1e-9).all() and gap.max() > 0
    for j in range(2):
        nodes = x[np.unique(deck.elements[deck.elsets[f"CELL_0_{j}"]])]
        r = np.hypot(nodes[:, 0] - (j + 0.5) * DESIGN.d, nodes[:, 1] - 0.5 * DESIGN.d)
        assert np.allclose(r, DESIGN.R, atol=1e-6)  # midside nodes projected on the cylinder
    d, a, t = DESIGN.d, DESIGN.a, DESIGN.t
    exact = ((2 * d + a) * (d + a) - 2 * math.pi * DESIGN.R**2) * (DESIGN.L + t)
    assert enclosed_volume(x, deck.elements) == pytest.approx(exact, rel=1e-4)
    swapped = deck.elements[:, [0, 1, 2, 5, 3, 4]]  # midside nodes in a wrong order: the test sees it
    assert enclosed_volume(x, swapped) != pytest.approx(exact, rel=1e-2)
    n = element_normals(deck)
    top = deck.elsets["PLATE_TOP"]
    assert np.allclose(n[top], (0, 0, 1))  # plate normals out of the cavity
    c = x[deck.elements[deck.elsets["CELL_0_1"], :3]].mean(axis=1)
    to_axis = np.array([1.5 * d, 0.5 * d, 0]) - c
    to_axis[:, 2] = 0
    assert (np.einsum("ij,ij->i", n[deck.elsets["CELL_0_1"]], to_axis) > 0).all()  # into the pore


def _deck_text(deck, tmp_path, fmt: str) -> str:
    write_shell_deck(deck, tmp_path / f"{fmt}.inp", fmt)
    return (tmp_path / f"{fmt}.inp").read_text()


def test_shell_deck_text(deck, tmp_path):
    """Sections with their thickness and offset 0, clamped walls, the load on every element with
    the sign that pushes along the (outward) normal, the buckle step."""
    ccx = _deck_text(deck, tmp_path, "calculix")
    sections = dict(re.findall(r"\*SHELL SECTION, ELSET=(\w+), MATERIAL=ELASTOMER, OFFSET=0\n([\d.]+)", ccx))
    assert {k: float(v) for k, v in sections.items()} == deck.thickness_mm
    assert ccx.count(", TYPE=S6, ELSET=BODY") == 1 and "SUPPORTS, 1, 6" in ccx
    loads = re.findall(r"^(\d+), P, (\S+)$", ccx, re.M)
    assert sorted(int(e) for e, _ in loads) == list(range(1, len(deck.elements) + 1))
    assert deck.p_ref_mpa > 0 and all(float(p) == pytest.approx(deck.p_ref_mpa, rel=1e-8) for _, p in loads)
    assert "*BUCKLE\n10\n" in ccx and f"{NU_SHELL_DECK}" in ccx
    abq = _deck_text(deck, tmp_path, "abaqus")
    mat = DESIGN.material
    assert "TYPE=STRI65" in abq and f"*ELASTIC\n{mat.E_mpa:.9g}, {mat.nu:.9g}\n" in abq
    assert "SUPPORTS, ENCASTRE" in abq
    for name in deck.sections:
        assert f"*SURFACE, NAME=CAV_{name}, TYPE=ELEMENT\n{name}, SNEG" in abq
        assert f"CAV_{name}, P, {deck.p_ref_mpa:.9g}" in abq


def test_export_fe_shell_cli(tmp_path, templates):
    out = tmp_path / "deck"
    src = tmp_path / "small.yaml"
    src.write_text(json.dumps(SMALL))
    args = ["export-fe", str(src), "-o", str(out), "--elements", "shell", "--fidelity", "coarse"]
    res = CliRunner().invoke(app, [*args, "--periodic"])
    assert res.exit_code == 2 and "--elements shell --periodic" in res.output and not out.exists()
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["elements"] == "shell" and manifest["elements_count"] > 0
    readme = (out / "README.md").read_text()
    assert "ccx -i buckle" in readme and "`CELL_0_1` (1.5 mm)" in readme
    assert "TYPE=S6" in (out / "buckle.inp").read_text()


def test_calculix_shell_deck_pushes_out_of_the_cavity(deck, tmp_path):
    """The deck's load in a static step: the cavity's volume grows (sum of u.n dA > 0 with the
    outward normals), so the pressure pushes out of the cavity."""
    exe = _ccx_or_skip()
    text = _deck_text(deck, tmp_path, "calculix")
    text = text.replace("*BUCKLE\n10\n", "*STATIC\n").replace(
        "*NODE FILE\nU\n", "*NODE PRINT, NSET=BODYN\nU\n"
    )
    all_nodes = "\n".join(
        ", ".join(str(i + 1) for i in range(k, min(k + 12, len(deck.nodes))))
        for k in range(0, len(deck.nodes), 12)
    )
    text = text.replace("*MATERIAL", f"*NSET, NSET=BODYN\n{all_nodes}\n*MATERIAL", 1)
    (tmp_path / "buckle.inp").write_text(text)
    dat = _run_ccx(exe, tmp_path, threads=1, timeout=600)
    u = np.zeros_like(deck.nodes)
    for line in dat.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit():
            u[int(parts[0]) - 1] = [float(v) for v in parts[1:]]
    x, n = deck.nodes, element_normals(deck)
    area = 0.5 * np.linalg.norm(
        np.cross(
            x[deck.elements[:, 1]] - x[deck.elements[:, 0]], x[deck.elements[:, 2]] - x[deck.elements[:, 0]]
        ),
        axis=1,
    )
    dv = area * np.einsum("ij,ij->i", u[deck.elements].mean(axis=1), n)
    assert dv.sum() > 0 and np.abs(u).max() > 0
    assert dv[deck.elsets["PLATE_TOP"]].sum() > 0 and dv[deck.elsets["CELL_0_0"]].sum() > 0
    assert np.abs(u[deck.nsets["SUPPORTS"]]).max() == 0.0  # the walls are clamped


def _frd_displacements(text: str) -> list[dict[int, list[float]]]:
    """The DISP blocks of a CalculiX ``.frd`` file (node id -> (ux, uy, uz)), in file order."""
    blocks: list[dict[int, list[float]]] = []
    block = None
    for line in text.splitlines():
        if line.startswith(" -4  DISP"):
            block = {}
            blocks.append(block)
        elif line.startswith(" -3"):
            block = None
        elif block is not None and line.startswith(" -1"):
            block[int(line[3:13])] = [float(line[13 + 12 * i : 25 + 12 * i]) for i in range(3)]
    return blocks


def _lobes(deck, disp: dict[int, list[float]]) -> list[int]:
    """Lobe count of each cylinder in a ccx mode (on the shell nodes), read as the FE stage does."""
    u = np.array([disp[i + 1] for i in range(len(deck.nodes))])
    cells = []
    for j in range(DESIGN.cols):
        mask = np.zeros(len(deck.nodes), dtype=bool)
        mask[np.unique(deck.elements[deck.elsets[f"CELL_0_{j}"]])] = True
        cells.append((0, j, (j + 0.5) * DESIGN.d, 0.5 * DESIGN.d, mask))
    z0, z1 = DESIGN.t / 2, 1.5 * DESIGN.t + DESIGN.L
    return [c.n for c in cell_modes(deck.nodes, u / np.abs(u).max(), cells, 0.5 * (z0 + z1), z1 - z0)]


def _midsurface_load(deck, text: str) -> str:
    """The deck with its ``*DLOAD ... P`` replaced by the same pressure as nodal forces on the
    mid-surface (*CLOAD; a uniform pressure's consistent load on a 6-node triangle: A/3 on each
    midside node, none on the corners), where the NGSolve shell applies it."""
    x, el, n = deck.nodes, deck.elements, element_normals(deck)
    area = 0.5 * np.linalg.norm(np.cross(x[el[:, 1]] - x[el[:, 0]], x[el[:, 2]] - x[el[:, 0]]), axis=1)
    force = np.zeros_like(x)
    for k in range(3, 6):
        np.add.at(force, el[:, k], (deck.p_ref_mpa * area / 3)[:, None] * n)
    lines = [f"{i + 1}, {d + 1}, {force[i, d]:.9g}" for i in np.unique(el[:, 3:]) for d in range(3)]
    start, end = text.index("*DLOAD"), text.index("*NODE FILE")
    return text[:start] + "\n".join(["*CLOAD", *lines]) + "\n" + text[end:]


def test_calculix_shell_deck_matches_ngsolve(deck, tmp_path, report):
    """ccx on the exported shell deck against the NGSolve Koiter shell on the same mesh under a
    dead load: the same lobe count in every cell, and a pcr below the shell's. ccx expands S6 into
    3-D wedges, so at h/R = 0.15 it is softer than a Koiter shell the way the 3-D solid is (issue
    12: the solid 18-20 % below the shell; -18.5 % on this design): measured -16.4 % here (-19 % at
    --fidelity fine). The window brackets that 3-D wall effect with the deck's mesh error (coarse ->
    fine -2.5 %); a Koiter-like deck (ratio near 1) or a lost load (factors far from 1) fails it.
    With the pressure moved to the mid-surface (nodal forces) ccx is -2.2 % from the shell (-6 % at
    --fidelity fine: the 3-D wall's own softness, the 6-12 % of issue 12's tube probe); 0.93-1.0."""
    exe = _ccx_or_skip()
    write_shell_deck(deck, tmp_path / "buckle.inp", "calculix")
    text = (tmp_path / "buckle.inp").read_text()
    (tmp_path / "buckle.inp").write_text(text.replace("*NODE FILE\nU\n", "*NODE FILE, OUTPUT=2D\nU\n"))
    factors = read_factors(_run_ccx(exe, tmp_path, threads=1, timeout=600))
    assert len(factors) == 10, "no buckling factors in buckle.dat"
    pcr_ccx = factors[0] * deck.p_ref_mpa
    res, run = analyse(DESIGN, fidelity="coarse", load="dead", mesh_check="off")
    ratio = 1000 * pcr_ccx / res.pcr_kpa
    lobes = _lobes(deck, _frd_displacements((tmp_path / "buckle.frd").read_text())[1])  # [0]: base state
    report(
        f"CalculiX S6 shell deck 1x2 L36 coarse: factor {factors[0]:.4f} x {1000 * deck.p_ref_mpa:.4f} kPa "
        f"= {1000 * pcr_ccx:.4f} kPa, n {lobes}; NGSolve shell, dead load, same mesh: {res.pcr_kpa:.4f} kPa, "
        f"n {[c.n for c in run.readings[0]]} ({100 * (ratio - 1):+.1f} %)"
    )
    assert lobes == [c.n for c in run.readings[0]]
    assert 0.78 < ratio < 0.90
    # The same pressure on the mid-surface, where the shell model puts it: the deck's *DLOAD acts on
    # the cavity face of the expanded wedge (R + h/2 on a cylinder), which is most of the gap.
    mid = tmp_path / "mid"
    mid.mkdir()
    (mid / "buckle.inp").write_text(_midsurface_load(deck, text))
    pcr_mid = read_factors(_run_ccx(exe, mid, threads=1, timeout=600))[0] * deck.p_ref_mpa
    report(
        f"CalculiX S6 shell deck, the pressure as mid-surface nodal forces: {1000 * pcr_mid:.4f} kPa "
        f"({100 * (1000 * pcr_mid / res.pcr_kpa - 1):+.1f} % against the NGSolve shell)"
    )
    assert 0.93 < 1000 * pcr_mid / res.pcr_kpa < 1.0


@pytest.mark.slow
def test_calculix_shell_deck_matches_solid(deck, tmp_path, report):
    """The same ccx run against the P3 solid model (validate --model solid --load dead, coarse):
    issue 12's agreement, within 3 %. Measured +2.5 %, the deck's coarse-mesh error (the fine deck
    lies 0.05 % from the solid). ccx expands the S6 shells into quadratic wedges through the wall,
    which bend as the P3 tetrahedra do; the C3D10 solid deck does not converge to 3 % at meshes ccx
    solves in a test (docs/fe.md, "CalculiX / Abaqus decks")."""
    exe = _ccx_or_skip()
    write_shell_deck(deck, tmp_path / "buckle.inp", "calculix")
    pcr_ccx = 1000 * read_factors(_run_ccx(exe, tmp_path, threads=1, timeout=600))[0] * deck.p_ref_mpa
    res, _ = analyse(DESIGN, fidelity="coarse", load="dead", mesh_check="off", model="solid")
    report(
        f"CalculiX S6 shell deck 1x2 L36 coarse: {pcr_ccx:.4f} kPa; P3 solid, dead load: "
        f"{res.pcr_kpa:.4f} kPa ({100 * (pcr_ccx / res.pcr_kpa - 1):+.1f} %)"
    )
    assert pcr_ccx == pytest.approx(res.pcr_kpa, rel=0.03)
