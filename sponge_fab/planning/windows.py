"""Pressure windows for selective actuation: between two groups of cells, the pressures at which the
first group is buckled (or grasping) and the next one is not.

Two kinds of numbers meet here and are kept apart:

* **predicted** — the analytical pcr of each cell, widened by the model's known error
  (:func:`sponge_fab.planning.margin.model_margin`);
* **user-supplied** — grasp/pinch pressures from the design's ``actuation`` block: measured per
  cell (taken as they are) or a ratio to the predicted pcr (then widened by the same margin);
* **predicted (nonlinear FE)** — where no measured value is given, the contact onsets of an
  inflation (``--onsets OUT/inflate.json``, :mod:`sponge_fab.planning.onsets`), widened by the
  nonlinear model's own margin.
"""

from __future__ import annotations

from dataclasses import dataclass

from sponge_fab.analytical import CellPrediction, Group, actuation_groups, predict
from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.planning.margin import Margin, model_margin

# A window is selective when its upper edge is at least this much above its lower edge: a set-point
# at the window's geometric centre then tolerates about +-9 % of regulator error or ripple.
MIN_WINDOW_REL = 0.2

MEASURED = "user-supplied, measured"
RATIO = "user-supplied ratio x predicted pcr, with the model margin"


@dataclass(frozen=True)
class Band:
    """Pressures ``lo_kpa .. hi_kpa``; empty when hi <= lo."""

    lo_kpa: float
    hi_kpa: float

    @property
    def selective(self) -> bool:
        """Wide enough to hold a pressure inside it: hi >= lo (1 + MIN_WINDOW_REL)."""
        return self.hi_kpa >= self.lo_kpa * (1.0 + MIN_WINDOW_REL)

    def as_list(self) -> list[float]:
        return [round(self.lo_kpa, 6), round(self.hi_kpa, 6)]


@dataclass(frozen=True)
class Hold:
    """A grasp/pinch pressure of one cell (kPa): nominal value, the band it may lie in, its source."""

    kpa: float
    band: Band
    source: str


@dataclass(frozen=True)
class Window:
    """Between group ``lower`` (buckled) and group ``lower + 1`` (not yet), 0-based group indices.

    ``predicted``: max pcr of the lower group .. min pcr of the upper group, as the model says;
    ``buckling``: the same with the margin (lower edge x (1 + m), upper edge x (1 - m));
    ``grasp``: pressures at which the lower group grasps and the upper one does not (None when the
    design gives no grasp data).
    """

    lower: int
    predicted: Band
    buckling: Band
    grasp: Band | None

    def as_dict(self) -> dict:
        return {
            "lower_group": self.lower,
            "upper_group": self.lower + 1,
            "predicted_kpa": self.predicted.as_list(),
            "with_margin_kpa": self.buckling.as_list(),
            "selective": self.buckling.selective,
            "grasp_kpa": self.grasp.as_list() if self.grasp else None,
            "grasp_selective": self.grasp.selective if self.grasp else None,
        }


@dataclass(frozen=True)
class WindowPlan:
    """Groups of cells by predicted pcr, the windows between them, and the grasp data used."""

    margin: Margin
    groups: tuple[Group, ...]
    windows: tuple[Window, ...]
    grasp: dict[tuple[int, int], Hold] | None
    grasp_source: str | None
    warnings: tuple[str, ...]

    @property
    def none_buckled_below_kpa(self) -> float:
        """Below this pressure (kPa) no cell is buckled, margin included."""
        return self.groups[0].pcr_min_kpa * (1.0 - self.margin.rel)

    @property
    def all_buckled_above_kpa(self) -> float:
        """Above this pressure (kPa) every cell is buckled, margin included."""
        return self.groups[-1].pcr_max_kpa * (1.0 + self.margin.rel)

    def as_dict(self) -> dict:
        """JSON-ready record (pressures in kPa)."""
        return {
            "margin": self.margin.as_dict(),
            "none_buckled_below_kpa": round(self.none_buckled_below_kpa, 6),
            "all_buckled_above_kpa": round(self.all_buckled_above_kpa, 6),
            "windows": [w.as_dict() for w in self.windows],
            "grasp_source": self.grasp_source,
            "grasp": None
            if self.grasp is None
            else [
                {"row": r, "col": c, "grasp_kpa": round(g.kpa, 6), "band_kpa": g.band.as_list()}
                for (r, c), g in sorted(self.grasp.items())
            ],
            "warnings": list(self.warnings),
        }


def cell_grasp(
    design: Design,
    cells: list[CellPrediction],
    margin: Margin,
    onsets: dict[tuple[int, int], float] | None = None,
) -> dict[tuple[int, int], Hold] | None:
    """Grasp/pinch pressure of each cell (None if neither the design nor ``onsets`` give any).

    Measured values (``actuation.grasp``) are taken as they are (band of zero width) and win;
    else a predicted contact onset from ``onsets`` (kPa by cell, :mod:`sponge_fab.planning.onsets`)
    widened by the nonlinear model's margin; else ``actuation.grasp_ratio`` times the predicted
    pcr, widened by the analytical margin. A cell left without any makes the whole set None only
    when no cell has one; otherwise it is an error (one line) naming the cell.
    """
    from sponge_fab.planning.onsets import PREDICTED, onset_margin

    act = design.actuation
    ratio = act.grasp_ratio if act else None
    if (act is None or act.grasp is None) and ratio is None and not onsets:
        return None
    out = {}
    for c in cells:
        measured = act.grasp_kpa(c.row, c.col) if act else None
        onset = (onsets or {}).get((c.row, c.col))
        if measured is not None:
            out[(c.row, c.col)] = Hold(measured, Band(measured, measured), MEASURED)
        elif onset is not None:
            m = onset_margin().rel
            out[(c.row, c.col)] = Hold(onset, Band(onset * (1 - m), onset * (1 + m)), PREDICTED)
        elif ratio is not None:
            p = ratio * c.pcr_kpa
            out[(c.row, c.col)] = Hold(p, Band(p * (1 - margin.rel), p * (1 + margin.rel)), RATIO)
        else:
            raise DesignError(
                f"cell ({c.row},{c.col}): no grasp pressure (no measured actuation.grasp, no "
                "contact onset in --onsets: give it an actuation.object_diameter and inflate again)"
            )
    return out


def pressure_windows(
    design: Design,
    model: str | None = None,
    cells: list[CellPrediction] | None = None,
    margin: Margin | None = None,
    onsets: dict[tuple[int, int], float] | None = None,
) -> WindowPlan:
    """Group the cells by predicted pcr and give the window between each consecutive pair.

    ``cells`` defaults to ``predict(design, model)``; ``margin`` to the model's published error
    (:func:`model_margin`). Pass both to use other predictions (e.g. FE) with their own margin.
    ``onsets``: predicted contact onsets (kPa by cell) for the grasp windows (see
    :func:`cell_grasp`).
    """
    model = model or design.model
    cells = cells if cells is not None else predict(design, model)
    margin = margin or model_margin(model)
    groups = actuation_groups(cells)
    grasp = cell_grasp(design, cells, margin, onsets)
    windows, warnings = [], []
    for k, (lo, hi) in enumerate(zip(groups, groups[1:], strict=False)):
        g_band = None
        if grasp is not None:
            g_band = Band(
                max(grasp[rc].band.hi_kpa for rc in lo.cells), min(grasp[rc].band.lo_kpa for rc in hi.cells)
            )
        w = Window(
            k,
            Band(lo.pcr_max_kpa, hi.pcr_min_kpa),
            Band(lo.pcr_max_kpa * (1 + margin.rel), hi.pcr_min_kpa * (1 - margin.rel)),
            g_band,
        )
        windows.append(w)
        if not w.buckling.selective:
            warnings.append(
                f"window {k + 1}-{k + 2} is too narrow for selective actuation: "
                f"{_band_text(w.buckling)} after the +-{100 * margin.rel:.1f} % model margin "
                f"(needs upper >= {1 + MIN_WINDOW_REL:g} x lower)"
            )
        if g_band is not None and not g_band.selective:
            warnings.append(
                f"grasp window {k + 1}-{k + 2} is too narrow for selective grasping: "
                f"{_band_text(g_band)} (needs upper >= {1 + MIN_WINDOW_REL:g} x lower)"
            )
    if grasp is not None:
        for c in cells:
            g = grasp[(c.row, c.col)]
            if g.source == MEASURED and g.kpa < c.pcr_kpa * (1 - margin.rel):
                warnings.append(
                    f"actuation.grasp of cell ({c.row},{c.col}) = {g.kpa:.3g} kPa lies below its "
                    f"predicted pcr {c.pcr_kpa:.3g} kPa even after the margin: check the measurement"
                )
    source = None if grasp is None else ", ".join(dict.fromkeys(g.source for g in grasp.values()))
    return WindowPlan(margin, tuple(groups), tuple(windows), grasp, source, tuple(warnings))


def _band_text(b: Band) -> str:
    if b.hi_kpa <= b.lo_kpa:
        return f"empty ({b.lo_kpa:.3f} kPa > {b.hi_kpa:.3f} kPa)"
    return f"{b.lo_kpa:.3f}-{b.hi_kpa:.3f} kPa"
