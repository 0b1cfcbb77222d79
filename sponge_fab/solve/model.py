"""From a design to buckling modes: mesh the mid-surface, set supports, assemble once, then solve
spectral windows on the same forms and read the modes.

Choices (see docs/fe.md): a linear HHJ Koiter shell on the mid-surfaces (cylinders h_ij, plates
t, side walls a), plane-stress small-strain tangent of the material card, cavity pressure as a
follower (or dead) load on every face, side walls clamped (as in the published experiments) or a
2 x 2 periodic supercell without walls whose rigid translation is removed by pinning one vertex.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import ngsolve as ngs
import numpy as np

from sponge_fab import progress
from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh import ShellMesh, cavity_surface, fidelity_table, maxh_for, mesh_surface
from sponge_fab.mesh.budget import check_size
from sponge_fab.solve.buckling import Forms, assemble_forms, definite_shift, window
from sponge_fab.solve.modes import CellMode, cell_modes, vertex_displacement
from sponge_fab.solve.shell import shell_space

# Two computed modes are the same mode when their pressures agree to this relative tolerance and
# their vectors are parallel (overlapping windows return some modes twice).
SAME_PRESSURE = 1e-6
SAME_VECTOR = 0.99


@dataclass
class ModelRun:
    """One meshed and assembled model, and every mode computed on it so far (ascending).

    ``windows`` records each spectral window: (shift, lowest, highest pressure found) in MPa.
    """

    shell: ShellMesh
    forms: Forms
    points: np.ndarray  # (nv, 3) vertex coordinates, mm
    cells: list[tuple[int, int, float, float, np.ndarray]]  # row, col, x, y, vertex mask
    z_mid: float
    length: float
    pcr_mpa: np.ndarray = field(default_factory=lambda: np.zeros(0))
    modes: list[np.ndarray] = field(default_factory=list)  # full coefficient vectors
    readings: list[list[CellMode]] = field(default_factory=list)
    windows: list[tuple[float, float, float]] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)
    cache: dict[str, Any] = field(default_factory=dict, repr=False)  # derived data of the outputs

    @property
    def ndof(self) -> int:
        return self.forms.ndof

    def vertex_modes(self, k: int) -> np.ndarray:
        """Nodal displacement (nv, 3) of mode ``k``, scaled so that the longest vertex
        displacement vector has length 1."""
        disp = self.vertex_displacement(self.modes[k])
        return disp / (float(np.linalg.norm(disp, axis=1).max()) or 1.0)

    def vertex_displacement(self, vec: np.ndarray) -> np.ndarray:
        """(nv, 3) nodal displacement of a full coefficient vector."""
        return vertex_displacement(vec, self.forms.space.fes.components[0].ndof // 3, len(self.points))

    def solve_window(self, shift_mpa: float, k: int, label: str = "") -> list[int]:
        """Compute the ``k`` modes nearest ``shift_mpa``, merge them into the run; returns the
        indices (into ``modes``) of the window's modes after merging."""
        t0 = time.perf_counter()
        with progress.step(f"spectral window{label} around {1000 * shift_mpa:.3f} kPa, {k} modes"):
            try:
                lam, vecs = window(self.forms, shift_mpa, k)
            except StageError:
                raise
            except Exception as exc:  # NGSolve raises plain exceptions (e.g. a singular factorisation)
                raise StageError(f"FE solve failed: {exc}") from None
        self.seconds["eigen"] = self.seconds.get("eigen", 0.0) + time.perf_counter() - t0
        positive = lam > 0
        if not positive.any():
            return []
        lam, vecs = lam[positive], vecs[:, positive]
        self.windows.append((shift_mpa, float(lam.min()), float(lam.max())))
        found = []
        for p, v in zip(lam, vecs.T, strict=True):
            found.append(self._merge(float(p), self.forms.full(v)))
        return sorted(set(found))

    def _merge(self, p: float, vec: np.ndarray) -> int:
        for k, q in enumerate(self.pcr_mpa):
            if abs(q - p) <= SAME_PRESSURE * p:
                other = self.modes[k]
                cos = abs(vec @ other) / (np.linalg.norm(vec) * np.linalg.norm(other) or 1.0)
                if cos > SAME_VECTOR:
                    return k
        pos = int(np.searchsorted(self.pcr_mpa, p))
        self.pcr_mpa = np.insert(self.pcr_mpa, pos, p)
        self.modes.insert(pos, vec)
        disp = self.vertex_displacement(vec)
        disp = disp / (np.abs(disp).max() or 1.0)
        self.readings.insert(pos, cell_modes(self.points, disp, self.cells, self.z_mid, self.length))
        return pos

    def first_window(self, shifts_mpa: Sequence[float], k: int) -> float:
        """The window holding mode 1, at the first of ``shifts_mpa`` (descending) below which no
        buckling pressure lies (a Cholesky factorisation proves it, :func:`definite_shift`).
        Returns the shift used (MPa)."""
        t0 = time.perf_counter()
        shift_mpa = definite_shift(self.forms, shifts_mpa)
        # the Cholesky factorisations of K0 + sA at the trial shifts (the last one is the window's)
        key = "cholesky_shifts"
        self.seconds[key] = self.seconds.get(key, 0.0) + time.perf_counter() - t0
        self.solve_window(shift_mpa, k, " 1")
        return shift_mpa


def build_model(
    design: Design,
    fidelity: str = "default",
    periodic: bool = False,
    follower: bool = True,
    walls: str = "clamped",
) -> ModelRun:
    """Mesh ``design`` at ``fidelity`` and assemble its forms (no eigen-solve yet).

    ``walls``: ``clamped`` (the side walls' displacement and rotation fixed) or ``free`` (the body
    held by a statically determinate 3-2-1 support on the bottom plate only, which carries no
    force: the cavity pressure on the closed surface is self-equilibrated)."""
    t0 = time.perf_counter()
    cfg = fidelity_table()[fidelity]
    check_size(design, "shell", fidelity, periodic)  # refused before the mesh is made
    with progress.step(f"mesh ({fidelity})"):
        surface = cavity_surface(design, periodic)
        shell = mesh_surface(surface, maxh_for(surface, design.R, fidelity), cfg["order"])
    mat = design.material
    clamped = None if periodic or walls == "free" else "wall_.*"
    space = shell_space(shell, mat.E_mpa, mat.nu, clamped=clamped, periodic=periodic)
    check_size(design, "shell", fidelity, periodic, exact=space.fes.ndof)  # and before any assembly
    fixed = _pin_one_vertex(space) if periodic else (_pin_3_2_1(space) if walls == "free" else None)
    try:
        forms = assemble_forms(space, sign=1.0, follower=follower, extra_fixed=fixed)
    except StageError:
        raise
    except Exception as exc:  # NGSolve raises plain exceptions
        raise StageError(f"FE assembly failed on {design.name}: {exc}") from None
    mesh = shell.mesh
    points = np.array([p.p for p in mesh.ngmesh.Points()])
    cells = _cell_vertices(mesh, design, periodic, points)
    run = ModelRun(
        shell,
        forms,
        points,
        cells,
        0.5 * (surface.z_bottom + surface.z_top),
        surface.z_top - surface.z_bottom,
    )
    run.seconds = {"mesh": shell.seconds, **forms.seconds, "model": time.perf_counter() - t0}
    return run


def _cell_vertices(mesh: ngs.Mesh, design: Design, periodic: bool, points: np.ndarray):
    names = mesh.GetBoundaries()
    members: dict[str, set[int]] = {}
    for el in mesh.Elements(ngs.BND):
        name = names[el.index]
        if name.startswith("cyl_"):
            members.setdefault(name, set()).update(v.nr for v in el.vertices)
    rows, cols = (2, 2) if periodic else (design.rows, design.cols)
    out = []
    for i in range(rows):
        for j in range(cols):
            mask = np.zeros(len(points), dtype=bool)
            mask[list(members[f"cyl_{i}_{j}"])] = True
            out.append((i, j, (j + 0.5) * design.d, (i + 0.5) * design.d, mask))
    return out


def _pin_3_2_1(space) -> list[int]:
    """A 3-2-1 support of a free body on three corners of the bottom plate: (x, y, z) at the corner
    nearest the origin, (y, z) at the +x corner, z at the +y corner. It removes the six rigid-body
    motions and nothing else."""
    mesh = space.shell.mesh
    names = mesh.GetBoundaries()
    verts = sorted(
        {v.nr for el in mesh.Elements(ngs.BND) if names[el.index] == "plate_bottom" for v in el.vertices}
    )
    if not verts:
        raise StageError("free walls: the mesh has no bottom plate to support")
    p = np.array([mesh.vertices[v].point for v in verts])
    picks = (np.argmin(p[:, 0] + p[:, 1]), np.argmax(p[:, 0] - p[:, 1]), np.argmax(p[:, 1] - p[:, 0]))
    a, b, c = (space.fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, verts[int(i)]))[:3] for i in picks)
    dofs = [*a, b[1], b[2], c[2]]
    if len(set(dofs)) != 6 or not all(space.free[d] for d in dofs):
        raise StageError("free walls: the 3-2-1 support found no three distinct free corners")
    return dofs


def _pin_one_vertex(space) -> list[int]:
    """The three displacement dofs of one free plate vertex: removes the supercell's rigid
    translations (the load is self-equilibrated, so the pin carries no force)."""
    mesh = space.shell.mesh
    names = mesh.GetBoundaries()
    for el in mesh.Elements(ngs.BND):
        if names[el.index] == "plate_bottom":
            for v in el.vertices:
                dofs = space.fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, v.nr))[:3]
                if all(space.free[d] for d in dofs):
                    return list(dofs)
    raise StageError("periodic supercell: found no free plate vertex to pin")
