"""Inverse design: wall thicknesses (or one common length L) that put each group of cells' analytical
pcr on a target pressure.

pcr grows monotonically with h (every mode's pressure does: D ~ h^3, membrane ~ h, the axial
tension per unit pressure does not depend on h) and falls monotonically with L (every mode's
pressure rises with m pi R / L), so a bracketing root finder (brentq) on a fixed range finds the one
solution or shows there is none. ``tests/test_planning.py`` checks the monotonicity on a grid.

Ranges searched:

* ``h``: from the process profile's ``min_cast_wall_mm`` (thinnest wall the molds cast) to
  ``THIN_SHELL_MAX_H_OVER_R * R`` (thin-shell validity), and below ``d - 2R`` (pores must not overlap);
* ``L``: over the analytical design map's R/L range (``DEFAULT_RBAR``); the design's own rules (the
  inlet must fit the wall) are then checked when the result is validated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import yaml
from scipy.optimize import brentq

from sponge_fab.analytical import critical_pressure
from sponge_fab.analytical.designspace import DEFAULT_RBAR
from sponge_fab.design import Design, design_from_dict
from sponge_fab.design.model import THIN_SHELL_MAX_H_OVER_R, expand_cell_field
from sponge_fab.errors import DesignError, StageError
from sponge_fab.profiles import load_profile
from sponge_fab.units import parse_quantity

Cells = tuple[tuple[int, int], ...]
H_DECIMALS = 4  # written h and L are rounded to 0.1 um: far below any mold's resolution
XTOL_MM = 1e-7


@dataclass(frozen=True)
class TargetGroup:
    """Cells that share one wall thickness, the target pcr (kPa) and how the user named them."""

    label: str
    cells: Cells
    pcr_kpa: float


@dataclass(frozen=True)
class Targets:
    """Target pcr per group. ``form`` is how they were given: all, rows, cols or cells."""

    form: str
    groups: tuple[TargetGroup, ...]

    def scaled(self, factors: dict[str, float]) -> Targets:
        """The same targets with group ``label`` multiplied by ``factors[label]``."""
        return Targets(
            self.form,
            tuple(TargetGroup(g.label, g.cells, g.pcr_kpa * factors.get(g.label, 1.0)) for g in self.groups),
        )


@dataclass(frozen=True)
class Inverse:
    """An inverse-design result: the new design, what was varied, and the analytical pcr reached."""

    design: Design
    targets: Targets
    vary: str
    achieved_kpa: dict[str, float]

    def as_dict(self) -> dict:
        return {
            "vary": self.vary,
            "form": self.targets.form,
            "L_mm": self.design.L,
            "groups": [
                {
                    "label": g.label,
                    "cells": [list(rc) for rc in g.cells],
                    "target_kpa": round(g.pcr_kpa, 6),
                    "h_mm": self.design.h[g.cells[0][0]][g.cells[0][1]],
                    "pcr_kpa": round(self.achieved_kpa[g.label], 6),
                }
                for g in self.targets.groups
            ],
        }


def parse_targets(value: Any, design: Design) -> Targets:
    """Targets in the forms ``h`` takes: one number (all cells, one group), ``{rows: [...]}``,
    ``{cols: [...]}`` or a rows x cols matrix (each cell its own group); kPa unless a unit is given.
    A string is read as YAML first (``"{rows: [0.94, 3.71]}"``). Raises :class:`DesignError`.
    """
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            raise DesignError(
                f"--target = {value!r}: not a number, {{rows: [...]}}, {{cols: [...]}} or a matrix"
            ) from None
    rows, cols = design.rows, design.cols
    try:
        pcr = expand_cell_field(value, rows, cols, "--target", _target_kpa)
    except ValueError as exc:
        raise DesignError(str(exc)) from None
    if isinstance(value, dict) and "rows" in value:
        groups = [TargetGroup(f"row {i}", tuple((i, j) for j in range(cols)), pcr[i][0]) for i in range(rows)]
        return Targets("rows", tuple(groups))
    if isinstance(value, dict):
        groups = [TargetGroup(f"col {j}", tuple((i, j) for i in range(rows)), pcr[0][j]) for j in range(cols)]
        return Targets("cols", tuple(groups))
    if isinstance(value, list | tuple):
        return Targets(
            "cells",
            tuple(
                TargetGroup(f"cell ({i},{j})", ((i, j),), pcr[i][j]) for i in range(rows) for j in range(cols)
            ),
        )
    everything = tuple((i, j) for i in range(rows) for j in range(cols))
    return Targets("all", (TargetGroup("all cells", everything, pcr[0][0]),))


def _target_kpa(value: Any) -> float:
    p = parse_quantity(value, "pressure", "kPa") * 1000.0
    if p <= 0:
        raise ValueError(f"{p:g} kPa: a target pcr must be positive")
    return p


def h_range(design: Design) -> tuple[float, float, str]:
    """Wall thicknesses (mm) the inverse search may use, and a phrase naming the limits."""
    cast = load_profile(design.process).min_cast_wall_mm
    thin = THIN_SHELL_MAX_H_OVER_R * design.R
    overlap = math.nextafter(design.d - 2 * design.R, 0.0)
    hi = min(thin, overlap)
    why_hi = (
        f"thin shell h/R <= {THIN_SHELL_MAX_H_OVER_R}"
        if thin <= overlap
        else f"no overlap 2R + h < d = {design.d:g} mm"
    )
    if hi <= cast:
        raise DesignError(
            f"h: no printable thin wall for R = {design.R:g} mm, d = {design.d:g} mm: process "
            f"{design.process} casts walls from {cast:g} mm, {why_hi} allows at most {hi:g} mm"
        )
    return cast, hi, f"from min_cast_wall_mm = {cast:g} mm of process {design.process} to {why_hi}"


def L_range(design: Design) -> tuple[float, float, str]:
    """Cylinder lengths (mm) the inverse search may use (the design map's R/L range)."""
    lo_rbar, hi_rbar = DEFAULT_RBAR
    return design.R / hi_rbar, design.R / lo_rbar, f"R/L in [{lo_rbar:g}, {hi_rbar:g}] (the design map)"


def _pcr_kpa(design: Design, h: float, L: float, model: str) -> float:
    mat = design.material
    return critical_pressure(design.R, L, h, design.d, mat.E_mpa, mat.nu, model).pcr_kpa


# Relative distance from the pressure at an end of the range within which a target is that end (the
# pcr of a design at the edge, recomputed, can differ from the target in the last digits).
EDGE_RTOL = 1e-12


def _solve(
    f: Callable[[float], float],
    lo: float,
    hi: float,
    target: float,
    label: str,
    what: str,
    unit_limits: str,
    increasing: bool,
) -> float:
    """Root of f(x) = target on [lo, hi]; DesignError naming the nearest reachable value if none."""
    f_lo, f_hi = f(lo), f(hi)
    p_min, p_max = (f_lo, f_hi) if increasing else (f_hi, f_lo)
    # a target at a bound, up to the rounding of pcr there (a design at the edge of the range)
    for bound, x_bound in ((f_lo, lo), (f_hi, hi)):
        if abs(target - bound) <= EDGE_RTOL * abs(bound):
            return x_bound
    if not p_min <= target <= p_max:
        if target < p_min:
            near, x_near = p_min, (lo if increasing else hi)
        else:
            near, x_near = p_max, (hi if increasing else lo)
        raise DesignError(
            f"target pcr for {label} = {target:g} kPa is out of reach: {what} in [{lo:.4g}, {hi:.4g}] mm "
            f"({unit_limits}) gives {p_min:.4g}-{p_max:.4g} kPa; nearest reachable {near:.4g} kPa "
            f"({what} = {x_near:.4g} mm)"
        )
    if target in (f_lo, f_hi):
        return lo if target == f_lo else hi
    return brentq(lambda x: f(x) - target, lo, hi, xtol=XTOL_MM, rtol=1e-12)


def inverse_h(design: Design, targets: Targets, model: str | None = None) -> Inverse:
    """Solve the wall thickness of each target group (L kept); cells outside every group keep h."""
    model = model or design.model
    lo, hi, limits = h_range(design)
    h = [list(row) for row in design.h]
    for g in targets.groups:
        x = _solve(
            lambda v: _pcr_kpa(design, v, design.L, model),
            lo,
            hi,
            g.pcr_kpa,
            g.label,
            "h",
            limits,
            increasing=True,
        )
        x = min(max(round(x, H_DECIMALS), lo), hi)
        for i, j in g.cells:
            h[i][j] = x
    new = _rebuild(design, {"h": [tuple(r) for r in h]})
    return Inverse(new, targets, "h", _achieved(new, targets, model))


def inverse_L(design: Design, targets: Targets, model: str | None = None) -> Inverse:
    """Solve one common length L so that the first cells to buckle do so at the single target."""
    if targets.form != "all":
        raise DesignError(
            "--vary L: one L serves all cells, so give one target (e.g. --target 1.2); "
            f"got targets per {targets.form}"
        )
    model = model or design.model
    lo, hi, limits = L_range(design)
    h_first = min(min(row) for row in design.h)  # the thinnest wall buckles first
    g = targets.groups[0]
    x = _solve(
        lambda v: _pcr_kpa(design, h_first, v, model),
        lo,
        hi,
        g.pcr_kpa,
        "the first cells",
        "L",
        limits,
        increasing=False,
    )
    new = _rebuild(design, {"L": round(x, H_DECIMALS)})
    return Inverse(
        new, targets, "L", {g.label: min(_pcr_kpa(new, v, new.L, model) for row in new.h for v in row)}
    )


def _rebuild(design: Design, changes: dict) -> Design:
    """The design with ``changes`` applied, validated again (overlap, inlet and all other rules).

    Measured grasp pressures belong to the old walls, so they are dropped (a ratio is kept).
    """
    data = {key: getattr(design, key) for key in type(design).model_fields}
    data.update(changes)
    if design.actuation is not None and design.actuation.grasp is not None:
        data["actuation"] = design.actuation.model_copy(update={"grasp": None})
    return design_from_dict(data, source="inverse design")


def design_mapping(base: dict, result: Inverse, name: str | None = None) -> dict:
    """The base design file's mapping with the solved ``h`` (or ``L``) written in the targets' form.

    Keys the user wrote (material card, units, inlet, ...) are kept as written; measured grasp
    pressures are dropped (they were measured on the old walls).
    """
    out = dict(base)
    d = result.design
    if result.vary == "L":
        out["L"] = d.L
    elif result.targets.form == "rows":
        out["h"] = {"rows": [d.h[i][0] for i in range(d.rows)]}
    elif result.targets.form == "cols":
        out["h"] = {"cols": [d.h[0][j] for j in range(d.cols)]}
    elif result.targets.form == "cells":
        out["h"] = [list(row) for row in d.h]
    else:
        out["h"] = d.h[0][0]
    if name:
        out["name"] = name
    act = out.get("actuation")
    if isinstance(act, dict) and "grasp" in act:
        act = {k: v for k, v in act.items() if k != "grasp"}
        if set(act) <= {"source"}:  # nothing left that the source could describe
            del out["actuation"]
        else:
            out["actuation"] = act
    check = design_from_dict(out, source="inverse design")
    if check.h != d.h or check.L != d.L:  # the mapping must load back to the solved design
        raise StageError("inverse design: the written mapping does not load back to the solved design")
    return out


def _achieved(design: Design, targets: Targets, model: str) -> dict[str, float]:
    return {
        g.label: _pcr_kpa(design, design.h[g.cells[0][0]][g.cells[0][1]], design.L, model)
        for g in targets.groups
    }
