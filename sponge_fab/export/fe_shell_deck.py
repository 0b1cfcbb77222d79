"""Ready-to-run shell buckling decks for CalculiX and Abaqus: the mid-surface mesh of the NGSolve
shell model (:func:`sponge_fab.solve.model.build_model`) as 6-node triangles, one shell section per
region with its own thickness, the side walls clamped, cavity pressure and a ``*BUCKLE`` step.

Mesh: :func:`sponge_fab.mesh.cavity_surface` meshed by :func:`sponge_fab.mesh.mesh_surface` at the
shell model's sizes, made second order by netgen's ``SecondOrder()`` (midside nodes projected on the
OCC faces). Element: ``S6`` for CalculiX (expanded into 15-node wedges), ``STRI65`` for Abaqus
(Abaqus has no S6; STRI65 is its 6-node triangular shell). Node order: corners, then the midside
nodes of edges 1-2, 2-3, 3-1, each midside node found geometrically (the one nearest its edge's
chord midpoint), and the corners ordered so that the element normal (x2 - x1) x (x3 - x1) points out
of the cavity, as the NGSolve shell mesh's face normals do.

Load: the cavity pressure pushes the wall out of the cavity, i.e. along the element normal.
CalculiX: ``*DLOAD elem, P, p_ref`` (its manual: a positive P is a pressure in the normal direction;
verified by a static run in tests/test_shell_deck.py). Abaqus: a surface-based load ``*DSLOAD`` on
the element sets' negative faces (``SNEG``, the cavity side), which pushes along +n whatever the sign
convention of the element-based label. A dead load, as CalculiX's ``*BUCKLE`` has no load stiffness:
compare with ``sponge-fab validate --load dead``.

Material: CalculiX gets the equivalent linear card at :data:`NU_SHELL_DECK` (its expanded wedges
lock near nu = 1/2; E' keeps the card's E / (1 - nu^2)); Abaqus the card's own small-strain tangent
E, nu (STRI65 is a small-strain plane-stress shell: no locking, and the tangent at the unloaded state
is all a ``*BUCKLE`` perturbation uses).

Supports: the side-wall regions clamped entirely (all dofs of every wall node), as the shell model's
``clamped="wall_.*"``. A periodic shell deck is not written (measured, see :data:`PERIODIC_REFUSAL`).
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.design import Design
from sponge_fab.export.fe_deck import (
    N_FACTORS,
    buckle_step_lines,
    element_lines,
    equivalent_modulus,
    header_lines,
    material_lines,
    run_and_read,
    set_lines,
)
from sponge_fab.mesh import cavity_surface, fidelity_table, maxh_for, mesh_surface

# CalculiX expands S6 into 15-node wedges, which lock as nu -> 1/2. Measured on the 1 x 2 L36 deck
# (coarse) with E' keeping the card's E / (1 - nu^2): pcr at nu' = 0.40 and 0.45 agree within
# 0.05 %; +0.7 % at 0.48, +1.8 % at 0.49, +3.5 % at 0.495, +8.8 % at 0.499, and erratic nearer 1/2
# (+6.9 % at 0.4999, +0.0 % at 0.49995). The deck therefore carries the equivalent linear card at:
NU_SHELL_DECK = 0.45
# Measured with ccx 2.20 on a periodic L36 cell (S6, *EQUATION on every node at x = 2d / y = 2d
# tying it to its image, static pressure): the expanded top and bottom nodes of a tied pair differ by
# up to 0.78 mm (largest displacement 8.5 mm) whether dofs 1-3 or 1-6 are tied, and the buckling
# pressure is the same to 4 digits: the equations tie the mid-surface translations only, the
# rotations stay free (a hinge along the cell boundary). Hence no periodic shell deck.
PERIODIC_REFUSAL = (
    "--elements shell --periodic: not written (CalculiX ties only the translations of an expanded "
    "shell's node through *EQUATION, not its rotations); use --elements solid --periodic, or a shell "
    "deck with side walls"
)
_EDGES = ((0, 1), (1, 2), (2, 0))  # midside nodes 4, 5, 6 of S6 / STRI65
_OUTWARD = {  # out-of-cavity normal of the flat regions
    "plate_bottom": (0, 0, -1),
    "plate_top": (0, 0, 1),
    "wall_xmin": (-1, 0, 0),
    "wall_xmax": (1, 0, 0),
    "wall_ymin": (0, -1, 0),
    "wall_ymax": (0, 1, 0),
}


@dataclass
class ShellDeck:
    """A meshed shell deck: nodes (mm), 6-node triangles (0-based, solver order, normals out of
    the cavity), element sets per region with their thickness, the clamped node set, p_ref."""

    design: Design
    nodes: np.ndarray
    elements: np.ndarray
    elsets: dict[str, list[int]]  # CELL_i_j, PLATE_*, WALL_* (one section each) and WALLS
    thickness_mm: dict[str, float]  # section elset -> shell thickness
    nsets: dict[str, list[int]]  # SUPPORTS: every node of a wall element
    p_ref_mpa: float
    fidelity: str

    @property
    def sections(self) -> list[str]:
        return sorted(self.thickness_mm)


def build_shell_deck(design: Design, fidelity: str = "default") -> ShellDeck:
    """Mesh the mid-surface of ``design`` (side walls included) at ``fidelity`` as the shell model."""
    surface = cavity_surface(design, periodic=False)
    shell = mesh_surface(surface, maxh_for(surface, design.R, fidelity), fidelity_table()[fidelity]["order"])
    ngmesh = shell.mesh.ngmesh
    ngmesh.SecondOrder()
    nodes = np.array([p.p for p in ngmesh.Points()])
    elements, regions = [], []
    for el in ngmesh.Elements2D():
        region = ngmesh.FaceDescriptor(el.index).bcname
        pts = [p.nr - 1 for p in el.points]
        if len(pts) != 6:
            raise RuntimeError(f"shell deck: a {len(pts)}-node surface element (expected 6)")
        elements.append(solver_order(nodes, pts, out_of_cavity(design, region, nodes[pts[:3]])))
        regions.append(region)
    elsets: dict[str, list[int]] = {}
    for e, region in enumerate(regions):
        elsets.setdefault(section_name(region), []).append(e)
    thickness = {section_name(r): h for r, h in surface.thickness_mm.items()}
    walls = sorted(e for name, ids in elsets.items() if name.startswith("WALL_") for e in ids)
    if walls:
        elsets["WALLS"] = walls
    elements_arr = np.array(elements, dtype=int)
    supports = sorted({int(n) for n in elements_arr[walls].ravel()}) if walls else []
    p_ref = min(c.buckling.pcr_mpa for c in predict(design))
    return ShellDeck(design, nodes, elements_arr, elsets, thickness, {"SUPPORTS": supports}, p_ref, fidelity)


def section_name(region: str) -> str:
    """Element-set name of a mid-surface region: cyl_i_j -> CELL_i_j, plate_top -> PLATE_TOP, ..."""
    return "CELL_" + region[4:] if region.startswith("cyl_") else region.upper()


def out_of_cavity(design: Design, region: str, corners: np.ndarray) -> np.ndarray:
    """Unit normal pointing out of the mid-surface cavity at the centroid of ``corners``, from the
    region's geometry (into the pore for a cylinder, away from the cavity for plates and walls)."""
    if not region.startswith("cyl_"):
        return np.array(_OUTWARD[region], dtype=float)
    row, col = (int(s) for s in region.split("_")[1:])
    c = corners.mean(axis=0)
    n = np.array([(col + 0.5) * design.d - c[0], (row + 0.5) * design.d - c[1], 0.0])
    return n / np.linalg.norm(n)


def solver_order(nodes: np.ndarray, pts: list[int], normal: np.ndarray) -> list[int]:
    """A netgen 6-node triangle in S6 / STRI65 order: corners with (x2 - x1) x (x3 - x1) along
    ``normal``, then the midside nodes of edges 1-2, 2-3, 3-1, each identified as the midside node
    nearest its edge's chord midpoint (netgen's own order is not relied on)."""
    corner = list(pts[:3])
    x = nodes[corner]
    if np.dot(np.cross(x[1] - x[0], x[2] - x[0]), normal) < 0:
        corner = [corner[0], corner[2], corner[1]]
    mids = list(pts[3:])
    out = list(corner)
    for a, b in _EDGES:
        chord = 0.5 * (nodes[corner[a]] + nodes[corner[b]])
        dist = [np.linalg.norm(nodes[m] - chord) for m in mids]
        k = int(np.argmin(dist))
        if dist[k] > 0.25 * np.linalg.norm(nodes[corner[a]] - nodes[corner[b]]):
            raise RuntimeError(
                f"shell deck: no midside node near the edge of corners {corner[a] + 1}, {corner[b] + 1}"
            )
        out.append(mids.pop(k))
    return out


def element_normals(deck: ShellDeck) -> np.ndarray:
    """(n, 3) unit normals (x2 - x1) x (x3 - x1) of the deck's elements (solver order)."""
    x = deck.nodes[deck.elements[:, :3]]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    return n / np.linalg.norm(n, axis=1)[:, None]


def write_shell_deck(deck: ShellDeck, path: Path, fmt: str, nu_deck: float = NU_SHELL_DECK) -> None:
    """Write the shell deck (``fmt`` = calculix | abaqus) to ``path``; ``nu_deck`` is the CalculiX
    card's Poisson's ratio (the equivalent linear card; the card's own nu writes the card as is)."""
    out = header_lines(deck.design, "side walls clamped, shell elements", deck.p_ref_mpa, deck.nodes)
    out += element_lines("S6" if fmt == "calculix" else "STRI65", deck.elements)
    out += set_lines(deck.elsets, deck.nsets)
    mat = deck.design.material
    # Abaqus: the card's exact small-strain tangent (all *BUCKLE uses; plane-stress shells do not lock)
    out += material_lines(
        mat, mat.nu if fmt == "abaqus" else nu_deck, "S6 expands into C3D15 wedges, which lock"
    )
    for name in deck.sections:
        out += [
            f"*SHELL SECTION, ELSET={name}, MATERIAL=ELASTOMER, OFFSET=0",
            f"{deck.thickness_mm[name]:.9g}",
        ]
    out += ["** side walls clamped: every wall node fixed (translations and rotations)", "*BOUNDARY"]
    out += ["SUPPORTS, 1, 6" if fmt == "calculix" else "SUPPORTS, ENCASTRE"]
    p = f"{deck.p_ref_mpa:.9g}"
    if fmt == "calculix":
        # positive P acts along the element normal, which points out of the cavity
        dload = ["*DLOAD", *(f"{e + 1}, P, {p}" for e in range(len(deck.elements)))]
    else:
        # a pressure on the SNEG faces (the cavity side) pushes along +n, out of the cavity
        for name in deck.sections:
            out += [f"*SURFACE, NAME=CAV_{name}, TYPE=ELEMENT", f"{name}, SNEG"]
        dload = ["*DSLOAD", *(f"CAV_{name}, P, {p}" for name in deck.sections)]
    out += buckle_step_lines(dload)
    path.write_text("\n".join(out))


README = """# Shell buckling deck for {name} (side walls clamped)

Written by `sponge-fab export-fe --elements shell` ({fmt}, fidelity {fidelity}).
Units: mm, N, MPa. {n_nodes} nodes, {n_elements} 6-node triangular shells ({etype}) on the
mid-surface of the cavity wall: the mesh of the NGSolve shell model (`sponge-fab validate`).

## Run

{run}

## Read pcr

The deck loads every shell element with the reference pressure p_ref = {p_ref:.6g} MPa
({p_ref_kpa:.4g} kPa, the analytical pcr of the design) and asks for {n_factors} buckling factors.
pcr of mode k = factor_k x p_ref. {read}

## What is in the deck

* element sets, each with its own `*SHELL SECTION` (offset 0: the nodes are the mid-surface):
{sections}
  `WALLS` (all side-wall elements), `BODY` (all); node set `SUPPORTS` (every node of a side-wall
  element);
* supports: the side walls clamped entirely (`SUPPORTS`: translations and rotations fixed), as
  the shell model clamps them;
* load: cavity pressure on every element, pushing out of the cavity (the element normals point
  out of the cavity); {load_text}
  A dead load: compare with `sponge-fab validate --load dead`;
* material: {material_text}
* the inlet fitting is omitted (the side wall is closed there).

## Accuracy

Measured on a 1 x 2 L36 array (h = 1.5 mm, plates and walls 3 mm, h/R = 0.15; ccx 2.20, dead
load; docs/fe.md, "Shell deck"): at `--fidelity coarse` the deck gives pcr 0.845 kPa, 16 % below
the NGSolve Koiter shell on the same mesh (`validate --load dead`, 1.011 kPa) and 2.5 % above the
P3 solid model (`validate --model solid --load dead`, 0.824 kPa); at `--fidelity fine` 0.823 kPa
(19 % below the shell's 1.017 kPa). Most of that gap is where the pressure acts: CalculiX expands
each S6 into a 15-node wedge through the wall and puts `P` on its cavity-side face (the real cavity
face, as the solid model does), while the NGSolve shell loads the mid-surface; with the pressure as
mid-surface nodal forces the deck is 2 % (coarse) to 6 % (fine) below the shell. Refine
(`--fidelity fine`) and compare two meshes before trusting the factors.
"""


def shell_readme_text(deck: ShellDeck, fmt: str, nu_deck: float = NU_SHELL_DECK) -> str:
    """The README of an exported shell deck folder."""
    mat = deck.design.material
    run, read = run_and_read(fmt)
    sections = textwrap.fill(
        ", ".join(f"`{name}` ({deck.thickness_mm[name]:g} mm)" for name in deck.sections) + ",",
        width=100,
        initial_indent="  ",
        subsequent_indent="  ",
    )
    if fmt == "calculix":
        load_text = "`*DLOAD elem, P, p_ref` (CalculiX: a positive P acts along the element normal)."
        material_text = (
            f"the equivalent linear card `*ELASTIC` E' = {equivalent_modulus(mat, nu_deck):.6g} MPa, "
            f"nu' = {nu_deck} (card: E = {mat.E_mpa:.6g} MPa, nu = {mat.nu:g}). E' keeps the card's "
            "plane-stress modulus E/(1 - nu^2); CalculiX's expanded shells are 3-D wedges, which lock near "
            "nu = 1/2 (pcr +9 % at nu = 0.499; docs/fe.md)."
        )
    else:
        load_text = "`*DSLOAD CAV_<set>, P, p_ref` on the cavity-side faces (`SNEG` of each set)."
        material_text = (
            f"the card's small-strain tangent `*ELASTIC` E = {mat.E_mpa:.6g} MPa, nu = {mat.nu:.6g}: the "
            "neo-Hookean card's tangent at the unloaded state, which is all the `*BUCKLE` perturbation "
            "uses (STRI65 is Abaqus's small-strain thin shell; plane stress, so nu near 1/2 does not "
            "lock). Not run here (no Abaqus on the build machine)."
        )
    return README.format(
        name=deck.design.name,
        fmt=fmt,
        fidelity=deck.fidelity,
        n_nodes=len(deck.nodes),
        n_elements=len(deck.elements),
        etype="S6" if fmt == "calculix" else "STRI65",
        run=run,
        p_ref=deck.p_ref_mpa,
        p_ref_kpa=1000 * deck.p_ref_mpa,
        n_factors=N_FACTORS,
        read=read,
        sections=sections,
        load_text=load_text,
        material_text=textwrap.fill(material_text, width=100, subsequent_indent="  "),
    )
