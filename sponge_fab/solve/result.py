"""The FE validation result: plain frozen values the report stage and the CLI consume."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

# The FE/analytical ratio per cell is flagged when it leaves 1 +- this fraction (FE is the
# reference: the published analytical model itself sits 20 % above the measurements at L = 25).
RATIO_FLAG = 0.15


@dataclass(frozen=True)
class FECell:
    """One cell, every reading from ONE mode: ``pcr_kpa`` is the lowest computed buckling pressure
    of a mode that moves the cell (amplitude >= PARTICIPATION of the largest), ``mode`` that mode's
    number (1-based, in ``FEResult.modes``), and ``n``, ``share`` (of that mode's squared radial
    amplitude) and ``orientation_deg`` are read from the same mode. ``analytical_kpa`` /
    ``analytical_n``: the analytical prediction; ``ratio`` = FE / analytical, ``flag`` when it
    leaves 1 +- RATIO_FLAG. The ``*_mode1`` fields are the cell's reading in mode 1. A cell no
    computed mode moves has ``pcr_kpa`` None and ``unreached`` says why (a failed check).
    """

    row: int
    col: int
    pcr_kpa: float | None
    mode: int | None
    n: int | None
    share: float | None
    orientation_deg: float | None
    analytical_kpa: float
    analytical_n: int
    ratio: float | None
    flag: bool
    n_mode1: int
    share_mode1: float
    participates_mode1: bool
    unreached: str = ""


@dataclass(frozen=True)
class Window:
    """One spectral window: its shift and the range of pressures it found (kPa), the modes it
    gave (1-based numbers in ``FEResult.modes``) and the cells of the group it was solved for."""

    shift_kpa: float
    lo_kpa: float
    hi_kpa: float
    modes: tuple[int, ...]
    group: tuple[tuple[int, int], ...]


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
    load: str = "follower"  # "follower" | "dead" (pressure that keeps its direction)
    windows: tuple[Window, ...] = ()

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

    @property
    def unreached(self) -> list[FECell]:
        """Cells no computed mode moves (each carries its reason): a failed check."""
        return [c for c in self.cells if c.pcr_kpa is None]

    def as_dict(self) -> dict:
        """JSON-ready record (pressures in kPa)."""
        out = {
            "design": self.design,
            "model": self.model,
            "supports": self.supports,
            "load": self.load,
            "fidelity": self.fidelity,
            "dofs": self.dofs,
            "pcr_kpa": round(self.pcr_kpa, 6),
            "pattern": self.pattern,
            "array_pattern": self.array_pattern,
            "group_modes": self.group_modes,
            "modes": [
                {
                    "pcr_kpa": round(m.pcr_kpa, 6),
                    "pattern": m.pattern,
                    "n": m.n,
                    "cells": [list(rc) for rc in m.cells],
                }
                for m in self.modes
            ],
            "cells": [_rounded(asdict(c)) for c in self.cells],
            "ratio_flag_threshold": RATIO_FLAG,
            "flagged_cells": [[c.row, c.col] for c in self.flagged],
            "unreached_cells": [[c.row, c.col] for c in self.unreached],
            "windows": [
                _rounded({**asdict(w), "modes": list(w.modes), "group": [list(g) for g in w.group]})
                for w in self.windows
            ],
            "timings_s": {k: round(v, 3) for k, v in self.timings_s.items()},
            "notes": list(self.notes),
        }
        if self.convergence is not None:
            c = self.convergence
            out["convergence"] = {
                "fidelity": c.fidelity,
                "pcr_kpa": round(c.pcr_kpa, 6),
                "dofs": c.dofs,
                "refined_fidelity": c.refined_fidelity,
                "refined_pcr_kpa": round(c.refined_pcr_kpa, 6),
                "refined_dofs": c.refined_dofs,
                "rel_diff": round(c.rel_diff, 6),
            }
        return out


def _rounded(d: dict) -> dict:
    return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}
