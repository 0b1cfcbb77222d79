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
class MeshLevel:
    """Mode-1 pcr (kPa) at one mesh level."""

    fidelity: str
    pcr_kpa: float
    dofs: int


@dataclass(frozen=True)
class Convergence:
    """The mesh-convergence evidence on mode 1: the chosen mesh and the level(s) it was checked
    against (``coarser``, ``finer`` or both; see docs/fe.md, "mesh check").

    ``change`` is the relative change of mode-1 pcr across the evidence pair, from its coarser to
    its finer mesh, relative to the finer: the pair is (chosen, finer) when the finer level was
    solved, else (coarser, chosen). Checked against the coarser level, ``|change|`` bounds the
    chosen mesh's error when each refinement at least halves the error (measured on the templates:
    the error was 48-82 % of that change, docs/fe.md); checked against the finer level it is the
    part of the chosen mesh's error the finer mesh removes, the smaller number.
    """

    chosen: MeshLevel
    coarser: MeshLevel | None = None
    finer: MeshLevel | None = None
    rule: str = ""

    def __post_init__(self) -> None:
        if self.coarser is None and self.finer is None:
            raise ValueError("mesh check: no level to compare the chosen mesh with")

    @property
    def evidence(self) -> str:
        """``"finer"`` or ``"coarser"``: the level the reported change is measured against."""
        return "finer" if self.finer is not None else "coarser"

    @property
    def pair(self) -> tuple[MeshLevel, MeshLevel]:
        """(coarser, finer) mesh of the evidence."""
        if self.finer is not None:
            return self.chosen, self.finer
        assert self.coarser is not None
        return self.coarser, self.chosen

    @property
    def change(self) -> float:
        lo, hi = self.pair
        return (hi.pcr_kpa - lo.pcr_kpa) / hi.pcr_kpa

    @property
    def levels(self) -> tuple[MeshLevel, ...]:
        """Every mesh solved, coarsest first."""
        return tuple(m for m in (self.coarser, self.chosen, self.finer) if m is not None)

    def summary(self) -> str:
        """One line: the two meshes of the evidence, the change and what it means."""
        lo, hi = self.pair
        meaning = (
            "the chosen mesh's error is at most about this"
            if self.evidence == "coarser"
            else "the finer mesh's own error comes on top"
        )
        return (
            f"{lo.pcr_kpa:.4f} kPa ({lo.fidelity}, {lo.dofs} dofs) -> {hi.pcr_kpa:.4f} kPa "
            f"({hi.fidelity}, {hi.dofs} dofs): {100 * self.change:+.2f} %; {meaning}"
        )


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
                "fidelity": c.chosen.fidelity,
                "pcr_kpa": round(c.chosen.pcr_kpa, 6),
                "dofs": c.chosen.dofs,
                "levels": [_rounded(asdict(m)) for m in c.levels],
                "evidence": c.evidence,
                "change": round(c.change, 6),
                "rule": c.rule,
            }
        return out


def _rounded(d: dict) -> dict:
    return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}
