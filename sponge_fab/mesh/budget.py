"""The bound on an FE model's size: every FE command (``validate``, ``build``'s FE and nonlinear
stages, ``inflate``, the sweeps' FE stages) refuses, before it meshes, a model whose estimated
number of unknowns lies above the limit, and again after meshing, on the exact count, before
anything is assembled.

The estimate needs no mesher: each region's mid-surface area over its element size squared (the
sizes of the fidelity tables), times the region's layers of elements through its thickness for
the solid, times a constant per model and order fitted to real meshes
(``tests/test_fe.py::test_the_size_estimate_follows_the_real_meshes`` holds it within its band).
The memory figure is a base plus a measured peak per unknown of the largest runs (docs/fe.md,
docs/nonlinear.md), so a refusal says what the run would have needed.

Two limits, each changed by an environment variable: the unknowns (:data:`DEFAULT_MAX_UNKNOWNS`,
``SPONGE_FAB_MAX_UNKNOWNS``) and the estimated peak memory (80 % of the machine's physical
memory, ``SPONGE_FAB_MAX_MEMORY_GB``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping

from sponge_fab.design import Design
from sponge_fab.errors import DesignError

ENV = "SPONGE_FAB_MAX_UNKNOWNS"
MEMORY_ENV = "SPONGE_FAB_MAX_MEMORY_GB"
# About 5x the largest model a bundled template makes at `fine` (the L46 4 x 4 shell, ~640 k).
DEFAULT_MAX_UNKNOWNS = 3_000_000
MEMORY_SHARE = 0.8  # of the machine's physical memory, the default memory bound
# Peak resident memory: a base (the imports, the mesh) and a cost per unknown (fes.ndof), from
# measured runs: the shell's L36 4 x 4 at default (241 k unknowns, 0.93 GB) and fine (1.27 GB);
# the nonlinear solid's walled L46 4 x 4 at coarse (462 k unknowns, 4.39 GB).
BASE_GB = 0.4
BYTES_PER_UNKNOWN = {"shell": 2_500, "solid": 9_000}
# Unknowns per (mid-surface area / element size^2): fitted to the bundled templates, walled and
# periodic, shell at coarse and default, solid at coarse (validate/size_estimate.py: the estimate
# over the real count lay within 0.90-1.07 for the shell, 0.98-1.04 for the solid). Every
# fidelity level of both tables has the order these were fitted at (2 for the shell, 3 for the
# solid).
SHELL_PER_CELL = 43.0
SOLID_PER_CELL = 225.0


def _positive(name: str, raw: str, kind: type) -> float:
    try:
        value = kind(raw.replace("_", ""))
    except ValueError:
        value = 0
    if not value > 0:
        raise DesignError(f"{name} = {raw!r}: must be a positive number")
    return value


def max_unknowns() -> int:
    """The limit on unknowns: ``SPONGE_FAB_MAX_UNKNOWNS`` if set, else the default."""
    raw = os.environ.get(ENV, "").strip()
    return int(_positive(ENV, raw, int)) if raw else DEFAULT_MAX_UNKNOWNS


def max_memory_gb() -> float:
    """The limit on the estimated peak memory: ``SPONGE_FAB_MAX_MEMORY_GB`` if set, else
    :data:`MEMORY_SHARE` of the machine's physical memory."""
    raw = os.environ.get(MEMORY_ENV, "").strip()
    if raw:
        return _positive(MEMORY_ENV, raw, float)
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not on this system: the unknowns bound alone
        return math.inf
    return MEMORY_SHARE * total / 1e9


def memory_gb(unknowns: int, model: str) -> float:
    """The estimated peak memory (GB) of a run with ``unknowns`` of ``model``."""
    return BASE_GB + unknowns * BYTES_PER_UNKNOWN[model] / 1e9


def _regions(design: Design, periodic: bool) -> list[tuple[str, float, float]]:
    """(kind, mid-surface area mm^2, thickness mm) of the model's regions."""
    d, R, t, L = design.d, design.R, design.t, design.L
    height = L + t  # between the plates' mid-planes
    if periodic:
        wx = wy = 2 * d
        cells = [design.h[0][0]] * 4
    else:
        wx, wy = design.cols * d + design.a, design.rows * d + design.a
        cells = [c.h for c in design.cells]
    plate = wx * wy - len(cells) * math.pi * R * R
    out = [("plate", plate, t), ("plate", plate, t)]
    out += [("cyl", 2 * math.pi * R * height, h) for h in cells]
    if not periodic:
        out.append(("wall", 2 * (wx + wy) * height, design.a))
    return out


def estimate_unknowns(design: Design, model: str, fidelity: str, periodic: bool = False) -> int:
    """The estimated number of unknowns (``fes.ndof``) of ``model`` (``shell`` or ``solid``) at
    ``fidelity``."""
    if model == "solid":
        from sponge_fab.mesh.sizes import solid_maxh

        maxh: Mapping[str, float] = solid_maxh(design, fidelity)
        cells = sum(
            area / maxh[kind] ** 2 * max(1.0, thick / maxh[kind])
            for kind, area, thick in _regions(design, periodic)
        )
        return int(SOLID_PER_CELL * cells)
    from sponge_fab.mesh.sizes import fidelity_table

    cfg = fidelity_table()[fidelity]
    size = {k: cfg[f"maxh_{k}_per_R"] * design.R for k in ("cyl", "plate", "wall")}
    cells = sum(area / size[kind] ** 2 for kind, area, _ in _regions(design, periodic))
    return int(SHELL_PER_CELL * cells)


def mesh_unknowns(design: Design, model: str, fidelity: str, periodic: bool = False) -> int:
    """The real count that :func:`estimate_unknowns` estimates: the model meshed and its space
    made (NGSolve; no assembly)."""
    if model == "solid":
        from sponge_fab.mesh.solid import mesh_body
        from sponge_fab.solve.solid import solid_space

        body = mesh_body(design, fidelity, periodic)
        mat = design.material
        return solid_space(body, mat.E_mpa, mat.nu, periodic=periodic).fes.ndof
    from sponge_fab.mesh.meshing import fidelity_table, maxh_for, mesh_surface
    from sponge_fab.mesh.surfaces import cavity_surface
    from sponge_fab.solve.shell import shell_space

    surface = cavity_surface(design, periodic)
    shell = mesh_surface(surface, maxh_for(surface, design.R, fidelity), fidelity_table()[fidelity]["order"])
    mat = design.material
    clamped = None if periodic else "wall_.*"
    return shell_space(shell, mat.E_mpa, mat.nu, clamped=clamped, periodic=periodic).fes.ndof


def check_size(
    design: Design, model: str, fidelity: str, periodic: bool = False, exact: int | None = None
) -> int:
    """Refuse a model above the limits: before meshing on the estimate, or after it on ``exact``
    (the mesh's unknowns). Returns the count checked. Raises :class:`DesignError` (exit 2)
    naming the model, the count, the memory it would need, the limit and how to change it."""
    count = exact if exact is not None else estimate_unknowns(design, model, fidelity, periodic)
    need, limit, memory = memory_gb(count, model), max_unknowns(), max_memory_gb()
    if count <= limit and need <= memory:
        return count
    what = (
        f"{count:,} unknowns" if exact is not None else f"about {count:,} unknowns (estimated before meshing)"
    )
    if count > limit:
        bound = f"above the limit of {limit:,} unknowns (raise it with {ENV}=N)"
    else:
        bound = f"above the {memory:.1f} GB this machine allows (raise it with {MEMORY_ENV}=GB)"
    coarser = "a coarser --fidelity, " if fidelity != "coarse" else ""
    raise DesignError(
        f"{design.name}: the {model} FE model at fidelity {fidelity!r} has {what} and would need "
        f"about {need:,.1f} GB, {bound}; choose {coarser}fewer cells or larger ones"
    )


__all__ = [
    "DEFAULT_MAX_UNKNOWNS",
    "ENV",
    "MEMORY_ENV",
    "check_size",
    "estimate_unknowns",
    "max_memory_gb",
    "max_unknowns",
    "memory_gb",
    "mesh_unknowns",
]
