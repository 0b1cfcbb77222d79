"""The FE validation result: plain frozen values the report stage and the CLI consume."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

# The FE/analytical ratio per cell is flagged when it leaves 1 +- this fraction (FE is the
# reference: the published analytical model itself sits 20 % above the measurements at L = 25).
RATIO_FLAG = 0.15


@dataclass(frozen=True)
class FECell:
    """One cell in mode 1: lobes ``n``, ``share`` of the mode's squared radial amplitude,
    lobe ``orientation_deg``; ``pcr_kpa`` is the lowest computed buckling pressure of a mode the
    cell takes part in (None if none of the computed modes moves it), ``analytical_kpa`` the
    analytical prediction and ``ratio`` = FE / analytical, ``flag`` when it leaves 1 +- RATIO_FLAG;
    ``n_at_pcr`` the cell's lobes in the mode that gives ``pcr_kpa`` (= ``n`` when it is mode 1).
    """

    row: int
    col: int
    n: int
    share: float
    orientation_deg: float
    participates: bool
    pcr_kpa: float | None
    analytical_kpa: float
    ratio: float | None
    flag: bool
    n_at_pcr: int | None = None  # lobes of the cell in the mode that gives its pcr_kpa


@dataclass(frozen=True)
class FEMode:
    """One buckling mode: pressure (kPa), global pattern, dominant n and participating cells."""

    pcr_kpa: float
    pattern: str
    n: int
    cells: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class Convergence:
    """Mode-1 pcr (kPa) at the chosen mesh and at one refinement, and their relative difference."""

    fidelity: str
    pcr_kpa: float
    dofs: int
    refined_fidelity: str
    refined_pcr_kpa: float
    refined_dofs: int

    @property
    def rel_diff(self) -> float:
        return (self.pcr_kpa - self.refined_pcr_kpa) / self.refined_pcr_kpa


@dataclass(frozen=True)
class FEResult:
    """Linear buckling of the whole design under cavity pressure (see docs/fe.md)."""

    design: str
    model: str  # "shell" | "solid"
    supports: str  # "side walls fixed" | "periodic 2x2"
    fidelity: str
    dofs: int
    modes: tuple[FEMode, ...]
    cells: tuple[FECell, ...]
    timings_s: dict[str, float]
    convergence: Convergence | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    group_modes: int = 1  # modes in the first buckling group (within 2 % of mode 1)
    array_pattern: str = ""  # pattern of that group (see analyse.first_group)
    load: str = "follower"  # cavity pressure: "follower" | "dead"

    @property
    def pcr_kpa(self) -> float:
        """Critical pressure of the array: mode 1 (kPa)."""
        return self.modes[0].pcr_kpa

    @property
    def pattern(self) -> str:
        return self.modes[0].pattern

    @property
    def flagged(self) -> list[FECell]:
        """Cells whose FE and analytical pcr disagree by more than RATIO_FLAG."""
        return [c for c in self.cells if c.flag]

    def as_dict(self) -> dict:
        """JSON-ready record (pressures in kPa)."""
        out = {
            "design": self.design, "model": self.model, "load": self.load, "supports": self.supports,
            "fidelity": self.fidelity, "dofs": self.dofs,
            "pcr_kpa": round(self.pcr_kpa, 6), "pattern": self.pattern,
            "array_pattern": self.array_pattern, "group_modes": self.group_modes,
            "modes": [
                {"pcr_kpa": round(m.pcr_kpa, 6), "pattern": m.pattern, "n": m.n,
                 "cells": [list(rc) for rc in m.cells]}
                for m in self.modes
            ],
            "cells": [_rounded(asdict(c)) for c in self.cells],
            "ratio_flag_threshold": RATIO_FLAG,
            "flagged_cells": [[c.row, c.col] for c in self.flagged],
            "timings_s": {k: round(v, 3) for k, v in self.timings_s.items()},
            "notes": list(self.notes),
        }
        if self.convergence is not None:
            c = self.convergence
            out["convergence"] = {
                "fidelity": c.fidelity, "pcr_kpa": round(c.pcr_kpa, 6), "dofs": c.dofs,
                "refined_fidelity": c.refined_fidelity, "refined_pcr_kpa": round(c.refined_pcr_kpa, 6),
                "refined_dofs": c.refined_dofs, "rel_diff": round(c.rel_diff, 6),
            }
        return out


def _rounded(d: dict) -> dict:
    return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}
