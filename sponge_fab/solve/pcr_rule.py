"""The buckling pressure read from a pressure-volume path (volume-controlled inflation).

Two rules, tried in this order (docs/inflate.md, "the pcr rule"):

* ``maximum``: the path has a limit point, the pressure's first local maximum after which it
  falls by more than ``DROP`` of the peak (a snap, as the experiments show). pcr is the peak of the
  parabola through the highest point and its two neighbours (the highest point itself when the
  parabola's vertex falls outside that bracket, or when the volume turns back there);
* ``slope-half``: no such drop (a plateau). pcr is the pressure where the secant slope dp/dV of
  the path first falls below half the initial slope, interpolated linearly in the slope between
  the two segments around the crossing. On a stiff pre-buckling branch followed by a flat
  post-buckling branch this is the knee, the "sudden change of slope" of the paper's Fig. 2.

If neither happens on the computed path there is no pcr (``p_mpa`` None, ``why`` says so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DROP = 0.005  # a peak counts when the pressure later falls 0.5 % below it
SLOPE_FRACTION = 0.5


@dataclass(frozen=True)
class PcrReading:
    """pcr (MPa, or None), the rule that gave it, the volume change there (mm^3), and why not."""

    p_mpa: float | None
    rule: str
    dv_mm3: float | None
    why: str = ""


def read_pcr(dv_mm3: np.ndarray, p_mpa: np.ndarray) -> PcrReading:
    """pcr of the path (``dv_mm3`` increasing, ``p_mpa`` the pressures; the first point is the
    reference state dV = 0, p = 0) by the module's rules."""
    dv, p = np.asarray(dv_mm3, dtype=float), np.asarray(p_mpa, dtype=float)
    if len(dv) < 3:
        return PcrReading(None, "none", None, f"the path has {len(dv)} points; at least 3 are needed")
    peak = _first_peak(p)
    if peak is not None:
        pk, dvk = _parabola_peak(dv[peak - 1 : peak + 2], p[peak - 1 : peak + 2])
        return PcrReading(pk, "maximum", dvk)
    slopes = np.diff(p) / np.diff(dv)
    s0 = slopes[0]
    below = np.flatnonzero(slopes < SLOPE_FRACTION * s0)
    if s0 <= 0:
        return PcrReading(None, "none", None, "the first step's pressure did not rise")
    if not len(below) or below[0] == 0:
        why = (
            "the slope dp/dV never fell below half of the first step's slope, and the pressure has no "
            "maximum: the path ends before buckling (raise --to-volume)"
            if not len(below)
            else "the slope fell below half already at the first step (take smaller steps)"
        )
        return PcrReading(None, "none", None, why)
    k = below[0]  # segment k (points k -> k+1) is the first one below; segment k-1 is above
    s_hi, s_lo = slopes[k - 1], slopes[k]
    w = (s_hi - SLOPE_FRACTION * s0) / (s_hi - s_lo)  # where between the two segments' slopes
    # the segments' slopes belong to their midpoints; interpolate p and dV between those
    dv_a, dv_b = 0.5 * (dv[k - 1] + dv[k]), 0.5 * (dv[k] + dv[k + 1])
    p_a, p_b = 0.5 * (p[k - 1] + p[k]), 0.5 * (p[k] + p[k + 1])
    return PcrReading(float(p_a + w * (p_b - p_a)), "slope-half", float(dv_a + w * (dv_b - dv_a)))


def _first_peak(p: np.ndarray) -> int | None:
    """Index of the first interior local maximum that the pressure later falls ``DROP`` below."""
    for k in range(1, len(p) - 1):
        if p[k] >= p[k - 1] and p[k] > p[k + 1] and p[k] > 0 and np.min(p[k + 1 :]) < (1 - DROP) * p[k]:
            return k
    return None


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


__all__ = ["DROP", "SLOPE_FRACTION", "PcrReading", "read_pcr"]
