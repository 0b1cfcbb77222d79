"""Per-cell analytical predictions for a design, and the actuation order they imply."""

from __future__ import annotations

from dataclasses import dataclass

from sponge_fab.analytical.shell import Buckling, critical_pressure
from sponge_fab.design import Design

# Cells whose pcr differ by less than this fraction buckle together (one group).
GROUP_REL_TOL = 0.02


@dataclass(frozen=True)
class CellPrediction:
    """Analytical result for cell (row, col): wall h (mm), pcr (MPa), lobes n, half-waves m."""

    row: int
    col: int
    h_mm: float
    buckling: Buckling

    @property
    def pcr_kpa(self) -> float:
        return self.buckling.pcr_kpa

    def as_dict(self) -> dict:
        """JSON-ready record with the documented keys (pressures in kPa)."""
        return {
            "row": self.row,
            "col": self.col,
            "h_mm": self.h_mm,
            "pcr_kpa": round(self.pcr_kpa, 6),
            "n": self.buckling.n,
            "m": self.buckling.m,
        }


@dataclass(frozen=True)
class Group:
    """Cells that buckle together, at pressures between ``pcr_min_kpa`` and ``pcr_max_kpa``."""

    cells: tuple[tuple[int, int], ...]
    pcr_min_kpa: float
    pcr_max_kpa: float
    n: tuple[int, ...]


def predict(design: Design, model: str | None = None) -> list[CellPrediction]:
    """Analytical pcr and lobe count of every cell, row by row (``model`` overrides the design's)."""
    model = model or design.model
    mat = design.material
    return [
        CellPrediction(
            c.row,
            c.col,
            c.h,
            critical_pressure(design.R, design.L, c.h, design.d, mat.E_mpa, mat.nu, model),
        )
        for c in design.cells
    ]


def actuation_groups(cells: list[CellPrediction], rel_tol: float = GROUP_REL_TOL) -> list[Group]:
    """Group cells by pcr (ascending): a new group starts where pcr jumps by more than rel_tol."""
    ordered = sorted(cells, key=lambda c: c.pcr_kpa)
    groups: list[list[CellPrediction]] = []
    for cell in ordered:
        if groups and cell.pcr_kpa <= groups[-1][0].pcr_kpa * (1 + rel_tol):
            groups[-1].append(cell)
        else:
            groups.append([cell])
    return [
        Group(
            cells=tuple((c.row, c.col) for c in g),
            pcr_min_kpa=g[0].pcr_kpa,
            pcr_max_kpa=g[-1].pcr_kpa,
            n=tuple(sorted({c.buckling.n for c in g})),
        )
        for g in groups
    ]
