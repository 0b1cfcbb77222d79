"""Ready-to-run buckling decks for CalculiX (``ccx``) and Abaqus: the body of a design meshed in
quadratic tetrahedra (C3D10), named sets, the card's material, supports, cavity pressure and a
``*BUCKLE`` step.

Mesher: netgen, on the same named OCC solid as ``validate --model solid``
(:func:`sponge_fab.mesh.solid.body_geometry`), so the deck and the NGSolve solid share geometry,
face names and element sizes, and a deck's buckling factors compare directly with the solid model.
gmsh would need a second geometry path (the STEP) and a re-derivation of every face name.

Material: the buckling step is a linear perturbation of the unloaded state, so what matters is the
card's small-strain tangent. The deck writes ``*HYPERELASTIC, NEO HOOKE`` (C10, D1 from the card)
for Abaqus, where C3D10H hybrid elements keep nu = 0.49995 free of locking. CalculiX has no hybrid
tetrahedra and its full-integration C3D10 locks as nu -> 1/2, so the CalculiX deck carries the
**equivalent linear card** ``*ELASTIC`` with ``NU_DECK`` and ``E' = E (1 - NU_DECK^2) / (1 - nu^2)``:
the plane-strain wall modulus ``E / (1 - nu^2)`` that governs the bending and hoop stiffness of the
walls is the card's exactly (see docs/fe.md for the measured effect).

Load: a reference pressure ``p_ref`` (MPa; the analytical pcr of the design, so the factors come out
near 1) on every cavity face as element-face loads ``*DLOAD ... P<k>`` (a dead load: CalculiX's
``*BUCKLE`` has no load-stiffness term). pcr = factor x p_ref.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from sponge_fab.analytical import predict
from sponge_fab.design import Design
from sponge_fab.mesh.solid import netgen_mesh

FORMATS = ("calculix", "abaqus")
ELEMENTS = ("solid", "shell")  # shell: sponge_fab.export.fe_shell_deck
NU_DECK = 0.45  # CalculiX: Poisson's ratio of the equivalent linear card (C3D10 does not lock here)
N_FACTORS = 10
# C3D10 faces (corner indices, 0-based) in Abaqus/CalculiX numbering: P1 .. P4.
_FACES = ((0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0))
_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))  # midside nodes 5 .. 10
_NETGEN_EDGES = {(0, 1): 4, (0, 2): 5, (0, 3): 6, (1, 2): 7, (1, 3): 8, (2, 3): 9}
_TOL = 1e-6


@dataclass
class Deck:
    """A meshed deck: nodes (mm), C3D10 connectivity (0-based, solver order), sets, loads."""

    design: Design
    periodic: bool
    nodes: np.ndarray
    elements: np.ndarray
    elsets: dict[str, list[int]]
    nsets: dict[str, list[int]]
    faces: dict[str, list[tuple[int, int]]]  # surface name -> (element, face 1..4)
    p_ref_mpa: float
    fidelity: str

    @property
    def cavity(self) -> list[tuple[int, int]]:
        return [f for name, fs in self.faces.items() for f in fs]


def build_deck(design: Design, fidelity: str = "default", periodic: bool = False) -> Deck:
    """Mesh the body at ``fidelity`` (the solid model's sizes) with quadratic tetrahedra."""
    _, ngmesh, _ = netgen_mesh(design, fidelity, periodic)
    ngmesh.SecondOrder()
    nodes = np.array([p.p for p in ngmesh.Points()])
    elements = np.array([_solver_order(nodes, [p.nr - 1 for p in el.points]) for el in ngmesh.Elements3D()])
    face_of = {}
    for e, conn in enumerate(elements):
        for k, f in enumerate(_FACES):
            face_of[tuple(sorted(int(conn[i]) for i in f))] = (e, k + 1)
    faces: dict[str, list[tuple[int, int]]] = {}
    face_nodes: dict[str, set[int]] = {}
    for el in ngmesh.Elements2D():
        name = ngmesh.FaceDescriptor(el.index).bcname
        pts = [p.nr - 1 for p in el.points]
        face_nodes.setdefault(name, set()).update(pts)
        if name.startswith(("cyl_", "plate_", "wall_")):
            faces.setdefault(name, []).append(face_of[tuple(sorted(pts[:3]))])
    elsets = _element_sets(design, nodes, elements, periodic)
    nsets = (
        {
            "SUPPORTS": sorted(
                set().union(
                    *(v for k, v in face_nodes.items() if k.startswith("outer_x") or k.startswith("outer_y"))
                )
            )
        }
        if not periodic
        else {}
    )
    for name in ("outer_bottom", "outer_top"):
        nsets[name.upper()] = sorted(face_nodes[name])
    p_ref = min(c.buckling.pcr_mpa for c in predict(design))
    return Deck(design, periodic, nodes, elements, elsets, nsets, faces, p_ref, fidelity)


def _solver_order(nodes: np.ndarray, pts: list[int]) -> list[int]:
    """Netgen's 10-node tetrahedron in Abaqus/CalculiX order, with positive volume."""
    corner = [0, 1, 2, 3]
    x = nodes[pts[:4]]
    if np.dot(np.cross(x[1] - x[0], x[2] - x[0]), x[3] - x[0]) < 0:
        corner = [0, 2, 1, 3]
    out = [pts[c] for c in corner]
    for a, b in _EDGES:
        i, j = sorted((corner[a], corner[b]))
        out.append(pts[_NETGEN_EDGES[(i, j)]])
    return out


def _element_sets(design: Design, nodes, elements, periodic: bool) -> dict[str, list[int]]:
    """CELL_i_j (cylinder walls), PLATE_BOTTOM, PLATE_TOP, WALLS, by element centroid."""
    c = nodes[elements[:, :4]].mean(axis=1)
    t, top = design.t, design.t + design.L
    rows, cols = (2, 2) if periodic else (design.rows, design.cols)
    sets: dict[str, list[int]] = {}
    for e, (x, y, z) in enumerate(c):
        if z < t:
            name = "PLATE_BOTTOM"
        elif z > top:
            name = "PLATE_TOP"
        elif x < 0 or y < 0 or x > cols * design.d or y > rows * design.d:
            name = "WALLS"
        else:
            name = f"CELL_{int(y // design.d)}_{int(x // design.d)}"
        sets.setdefault(name, []).append(e)
    return sets


def periodic_equations(deck: Deck) -> list[tuple[int, int]]:
    """(dependent node, independent node) pairs tying x = 2d to x = 0 and y = 2d to y = 0; every
    node on a periodic face maps to its image with both coordinates reduced (no chains)."""
    w = 2 * deck.design.d
    x, y = deck.nodes[:, 0], deck.nodes[:, 1]
    on_hi = (np.abs(x - w) < _TOL) | (np.abs(y - w) < _TOL)
    tree = cKDTree(deck.nodes)
    pairs = []
    for n in np.flatnonzero(on_hi):
        image = deck.nodes[n].copy()
        for axis in (0, 1):
            if abs(image[axis] - w) < _TOL:
                image[axis] = 0.0
        dist, m = tree.query(image)
        if dist > 1e-4:
            raise ValueError(f"periodic deck: node {n + 1} at {deck.nodes[n]} has no image")
        pairs.append((int(n), int(m)))
    return pairs


def _lines(ids, per_line: int = 12) -> list[str]:
    ids = [str(i + 1) for i in ids]
    return [", ".join(ids[k : k + per_line]) for k in range(0, len(ids), per_line)]


def header_lines(design: Design, supports: str, p_ref_mpa: float, nodes: np.ndarray) -> list[str]:
    """The deck's title comments, ``*HEADING`` and ``*NODE`` block (1-based node ids)."""
    out = [
        f"** sponge-fab buckling deck: {design.name}, {supports}",
        f"** units mm, N, MPa; reference pressure p_ref = {p_ref_mpa:.6g} MPa "
        f"({1000 * p_ref_mpa:.4g} kPa); pcr = buckling factor x p_ref",
        "*HEADING",
        f"sponge-fab {design.name}",
        "*NODE",
    ]
    return out + [f"{i + 1}, {x:.9g}, {y:.9g}, {z:.9g}" for i, (x, y, z) in enumerate(nodes)]


def element_lines(etype: str, elements: np.ndarray) -> list[str]:
    """``*ELEMENT`` block (all elements in ``BODY``) and 1-based connectivity."""
    out = [f"*ELEMENT, TYPE={etype}, ELSET=BODY"]
    return out + [f"{e + 1}, " + ", ".join(str(n + 1) for n in conn) for e, conn in enumerate(elements)]


def set_lines(elsets: dict[str, list[int]], nsets: dict[str, list[int]]) -> list[str]:
    """``*ELSET`` and ``*NSET`` blocks (0-based ids in, 1-based out)."""
    out = []
    for name, ids in sorted(elsets.items()):
        out += [f"*ELSET, ELSET={name}", *_lines(ids)]
    for name, ids in sorted(nsets.items()):
        out += [f"*NSET, NSET={name}", *_lines(ids)]
    return out


def equivalent_modulus(material, nu_deck: float) -> float:
    """E' with E' / (1 - nu_deck^2) = E / (1 - nu^2) (the card's plane-strain wall modulus), MPa."""
    return material.E_mpa * (1 - nu_deck**2) / (1 - material.nu**2)


def material_lines(material, nu_deck: float | None, why: str = "") -> list[str]:
    """``*MATERIAL, NAME=ELASTOMER``: the card's neo-Hookean law (``nu_deck`` None), the card's
    linear tangent (``nu_deck`` = the card's nu) or the equivalent linear card at ``nu_deck``
    (``why`` says why, in the deck's comment)."""
    out = ["*MATERIAL, NAME=ELASTOMER"]
    if nu_deck is None:
        mu, kappa = material.shear_modulus_mpa, material.bulk_modulus_mpa
        return out + ["*HYPERELASTIC, NEO HOOKE", f"{mu / 2:.9g}, {2 / kappa:.9g}"]
    if nu_deck == material.nu:
        return out + ["*ELASTIC", f"{material.E_mpa:.9g}, {material.nu:.9g}"]
    return out + [
        f"** equivalent linear card: E' = E (1 - {nu_deck}^2) / (1 - nu^2), card E = "
        f"{material.E_mpa:.6g} MPa, nu = {material.nu:g} ({why}; see README)",
        "*ELASTIC",
        f"{equivalent_modulus(material, nu_deck):.9g}, {nu_deck}",
    ]


def buckle_step_lines(dload: list[str]) -> list[str]:
    """The ``*BUCKLE`` step with ``N_FACTORS`` factors under the reference load ``dload``."""
    return ["*STEP", "*BUCKLE", f"{N_FACTORS}", *dload, "*NODE FILE", "U", "*END STEP", ""]


def write_deck(deck: Deck, path: Path, fmt: str) -> None:
    """Write the deck (``fmt`` = calculix | abaqus) to ``path``."""
    supports = "periodic 2x2 cell" if deck.periodic else "side walls fixed"
    out = header_lines(deck.design, supports, deck.p_ref_mpa, deck.nodes)
    out += element_lines("C3D10" if fmt == "calculix" else "C3D10H", deck.elements)
    out += set_lines(deck.elsets, deck.nsets)
    for name, fs in sorted(deck.faces.items()):
        out.append(f"*SURFACE, NAME=CAV_{name.upper()}, TYPE=ELEMENT")
        out += [f"{e + 1}, S{k}" for e, k in fs]
    nu_deck = None if fmt == "abaqus" else NU_DECK
    out += material_lines(deck.design.material, nu_deck, "C3D10 locks as nu -> 1/2")
    out += ["*SOLID SECTION, ELSET=BODY, MATERIAL=ELASTOMER", ""]
    if deck.periodic:
        for dep, ind in periodic_equations(deck):
            for dof in (1, 2, 3):
                out += ["*EQUATION", "2", f"{dep + 1}, {dof}, 1.0, {ind + 1}, {dof}, -1.0"]
        pin = deck.nsets["OUTER_BOTTOM"][0]
        out += [
            "** one node pinned: removes the cell's rigid translation (no reaction: the load "
            "is self-equilibrated)",
            "*BOUNDARY",
            f"{pin + 1}, 1, 3",
        ]
    else:
        out += ["*BOUNDARY", "SUPPORTS, 1, 3"]
    out += buckle_step_lines(["*DLOAD", *(f"{e + 1}, P{k}, {deck.p_ref_mpa:.9g}" for e, k in deck.cavity)])
    path.write_text("\n".join(out))


def read_factors(dat_text: str) -> list[float]:
    """Buckling factors from a CalculiX ``.dat`` file (the table after BUCKLING FACTOR OUTPUT)."""
    factors, on = [], False
    for line in dat_text.splitlines():
        if "B U C K L I N G" in line:
            on = True
            continue
        parts = line.split()
        if on and len(parts) == 2:
            try:
                factors.append(float(parts[1]))
                int(parts[0])
            except ValueError:
                continue
    return factors


README = """# Buckling deck for {name} ({supports})

Written by `sponge-fab export-fe` ({fmt}, {elements} elements, fidelity {fidelity}).
Units: mm, N, MPa. {n_nodes} nodes, {n_elements} quadratic tetrahedra ({etype}).

## Run

{run}

## Read pcr

The deck loads every cavity face with the reference pressure p_ref = {p_ref:.6g} MPa
({p_ref_kpa:.4g} kPa, the analytical pcr of the design) and asks for {n_factors} buckling factors.
pcr of mode k = factor_k x p_ref. {read}

## What is in the deck

* sets: element sets `CELL_i_j` (cylinder walls, row i, column j), `PLATE_BOTTOM`, `PLATE_TOP`,
  `WALLS`, `BODY` (all); node sets `SUPPORTS` (outer faces of the side walls), `OUTER_BOTTOM`,
  `OUTER_TOP`; surfaces `CAV_<face>` (the cavity faces: `CAV_CYL_i_j`, `CAV_PLATE_BOTTOM`,
  `CAV_PLATE_TOP`, `CAV_WALL_*`);
* supports: {support_text};
* load: cavity pressure as element-face loads (`*DLOAD ... P1..P4`), a dead load (the direction
  does not follow the wall): compare with `sponge-fab validate --model solid --load dead`;
* material: {material_text}
* the inlet fitting and its bore are omitted (the side wall is closed there).

## Accuracy

Quadratic tetrahedra with about one element through a wall are stiff in bending: on the periodic
L36 cell the CalculiX deck at `--fidelity coarse` gives a pcr 26 % above the converged P3 solid model,
while it matches NGSolve's quadratic tetrahedra on the same mesh within 2 % (docs/fe.md, "CalculiX /
Abaqus decks"). Quadratic tetrahedra converge slowly here: +7.5 % with cylinder tets of 2 h
(`--fidelity fine`), +3.4 % at 0.75 h, the rest in the plates. For an answer within 3 % of the solid
model, export the shell deck (`--elements shell`, walled designs): ccx expands it into quadratic
wedges through the wall, +2.5 % at `--fidelity coarse` and -0.05 % at `fine` on a 1 x 2 L36 design.
"""


def run_and_read(fmt: str) -> tuple[str, str]:
    """The README's "how to run" command and "where the factors are" sentence for ``fmt``."""
    if fmt == "calculix":
        return (
            "    ccx -i buckle        # CalculiX 2.20 (Debian package calculix-ccx)",
            "CalculiX writes the factors to `buckle.dat` under `B U C K L I N G   F A C T O R   "
            "O U T P U T` (columns: mode number, factor); mode shapes go to `buckle.frd`.",
        )
    return (
        "    abaqus job=buckle interactive",
        "Abaqus lists the eigenvalues (the factors) in `buckle.dat` and in the .odb.",
    )


def readme_text(deck: Deck, fmt: str) -> str:
    """The README of an exported deck folder."""
    mat = deck.design.material
    run, read = run_and_read(fmt)
    if fmt == "calculix":
        etype = "C3D10"
        material_text = (
            f"the equivalent linear card `*ELASTIC` E' = {equivalent_modulus(mat, NU_DECK):.6g}"
            f" MPa, nu' = {NU_DECK} (card: E = {mat.E_mpa:.6g} MPa, nu = {mat.nu:g}). CalculiX has no "
            "hybrid tetrahedra and C3D10 locks as nu -> 1/2; E' keeps the wall modulus E/(1 - nu^2) of "
            "the card (measured effect on pcr below 1 %, docs/fe.md)."
        )
    else:
        etype = "C3D10H"
        material_text = (
            f"the card's neo-Hookean `*HYPERELASTIC, NEO HOOKE` (C10 = "
            f"{mat.shear_modulus_mpa / 2:.6g} MPa, D1 = {2 / mat.bulk_modulus_mpa:.6g} 1/MPa), "
            "hybrid C3D10H elements (no volumetric locking); `*BUCKLE` uses its tangent "
            "at the unloaded state."
        )
    support_text = (
        "periodic 2 x 2 cell: `*EQUATION`s tie every node at x = 2d (y = 2d) to its image at "
        "x = 0 (y = 0); one node of `OUTER_BOTTOM` is pinned against rigid translation"
        if deck.periodic
        else "the outer faces of the side walls fixed (`SUPPORTS`, u = 0)"
    )
    return README.format(
        name=deck.design.name,
        supports="periodic 2x2 cell" if deck.periodic else "side walls fixed",
        fmt=fmt,
        elements="solid",
        fidelity=deck.fidelity,
        n_nodes=len(deck.nodes),
        n_elements=len(deck.elements),
        etype=etype,
        run=run,
        p_ref=deck.p_ref_mpa,
        p_ref_kpa=1000 * deck.p_ref_mpa,
        n_factors=N_FACTORS,
        read=read,
        support_text=support_text,
        material_text=material_text,
    )
