"""The buckling pressure read from a pressure-volume path (volume-controlled inflation).

Three rules (docs/inflate.md, "the pcr rule"), tried in this order:

* ``maximum``: the path has a limit point, the pressure's first local maximum after which it
  falls by more than ``DROP`` of the peak (a snap, as the experiments show). pcr is the peak of the
  parabola through the highest point and its two neighbours (the highest point itself when the
  parabola's vertex falls outside that bracket, or when the volume turns back there);
* ``snap-back``: the volume turns back (the path's next state has less volume than the last)
  before the pressure has fallen ``DROP`` below a maximum: under volume control, as in the
  experiment, the body cannot follow the path there and jumps at that volume (a snap-back,
  :func:`sponge_fab.solve.inflate.snaps`); pcr is the pressure of the state at that largest
  volume. A fall of the pressure after the turn does not make a maximum: those states lie on
  branches the experiment jumps over;
* ``knee``: no such drop (the pressure keeps rising after buckling). pcr is the pressure at the
  state where the slope dp/dV of the path drops the most from one segment to the next (relative to
  the slope before), counted as buckling only if the slope later falls below ``KNEE_FRACTION`` of
  the largest slope before that state: the paper's "sudden change in slope" of its Fig. 2.

If neither happens on the computed path there is no pcr (``p_mpa`` None, ``why`` says so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DROP = 0.005  # a peak counts when the pressure later falls 0.5 % below it
KNEE_FRACTION = 0.7


@dataclass(frozen=True)
class PcrReading:
    """pcr (MPa, or None), the rule that gave it, the volume change there (mm^3), and why not."""

    p_mpa: float | None
    rule: str
    dv_mm3: float | None
    why: str = ""


def read_pcr(dv_mm3: np.ndarray, p_mpa: np.ndarray) -> PcrReading:
    """pcr of the path (``dv_mm3`` the volume changes in path order, ``p_mpa`` the pressures;
    the first point is the reference state dV = 0, p = 0) by the module's rules."""
    dv, p = np.asarray(dv_mm3, dtype=float), np.asarray(p_mpa, dtype=float)
    if len(dv) < 3:
        return PcrReading(None, "none", None, f"the path has {len(dv)} points; at least 3 are needed")
    # a maximum counts only if the pressure falls DROP below it before the volume turns back: the
    # states after the turn lie on branches the experiment jumps over
    turn = _first_turn(dv, p)
    peak = _first_peak(p if turn is None else p[: turn + 1])
    if peak is not None:
        pk, dvk = _parabola_peak(dv[peak - 1 : peak + 2], p[peak - 1 : peak + 2])
        return PcrReading(pk, "maximum", dvk)
    if turn is not None:
        return PcrReading(float(p[turn]), "snap-back", float(dv[turn]))
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.diff(p) / np.diff(dv)
        if not slopes[0] > 0:
            return PcrReading(None, "none", None, "the first step's pressure did not rise")
        # the relative drop of the slope at the states 1 .. n-2 (none after a non-rising segment)
        drops = np.where(slopes[:-1] > 0, (slopes[:-1] - slopes[1:]) / slopes[:-1], -np.inf)
    for k in np.argsort(-drops):
        state = int(k) + 1
        before = float(np.max(slopes[:state]))
        if drops[k] > 0 and float(np.min(slopes[state:])) < KNEE_FRACTION * before:
            return PcrReading(float(p[state]), "knee", float(dv[state]))
        break  # only the largest drop is a candidate
    return PcrReading(
        None,
        "none",
        None,
        f"the pressure has no maximum and its slope never fell below {KNEE_FRACTION:.0%} of the "
        "slope before: the path ends before buckling (raise --to-volume)",
    )


def _first_peak(p: np.ndarray) -> int | None:
    """Index of the first interior local maximum that the pressure later falls ``DROP`` below."""
    for k in range(1, len(p) - 1):
        if p[k] >= p[k - 1] and p[k] > p[k + 1] and p[k] > 0 and np.min(p[k + 1 :]) < (1 - DROP) * p[k]:
            return k
    return None


def _first_turn(dv: np.ndarray, p: np.ndarray) -> int | None:
    """Index of the first state after which the volume falls (the path turns back in volume)."""
    back = np.flatnonzero((dv[2:] < dv[1:-1]) & (p[1:-1] > 0))
    return int(back[0]) + 1 if len(back) else None


def _parabola_peak(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Vertex of the parabola through three points, or the middle point if it lies outside them
    (or if the volume turned back between them: a snap-back)."""
    if not x[0] < x[1] < x[2]:
        return float(y[1]), float(x[1])
    c2, c1, c0 = np.polyfit(x, y, 2)
    if c2 < 0:
        xv = -c1 / (2 * c2)
        if x[0] <= xv <= x[2]:
            return float(c0 + c1 * xv + c2 * xv * xv), float(xv)
    return float(y[1]), float(x[1])


__all__ = ["DROP", "KNEE_FRACTION", "PcrReading", "read_pcr"]
