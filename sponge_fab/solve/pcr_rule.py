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
* ``knee``: no such drop (the pressure keeps rising after buckling): the paper's "sudden change in
  slope" of its Fig. 2. The knee is found at the state where the slope dp/dV of the path drops the
  most from one segment to the next (relative to the slope before), counted as buckling only if
  the slope later falls below ``KNEE_FRACTION`` of the largest slope before that state. Its place
  is where the two tangents meet: the line of the steepest segment before that state and the line
  of the flattest segment after it (the first local minimum of the slope). pcr is the path's
  pressure at that volume (linear between the two states around it). Reading the state itself
  would tie pcr to where the states happen to lie on a gradual turn: on the periodic L25 cell at
  step scales 1, 1/2 and 1/4 the state's pressure spread over 3 %, the tangents' reading over
  0.26 % (docs/inflate.md).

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
    k = int(np.argmax(drops))  # only the largest drop is a candidate
    state = k + 1
    if drops[k] > 0 and float(np.min(slopes[state:])) < KNEE_FRACTION * float(np.max(slopes[:state])):
        v_knee, on = _tangents_meet(dv, p, slopes, state), on_volume_path(dv)  # on: rising volumes
        return PcrReading(float(np.interp(v_knee, dv[on], p[on])), "knee", v_knee)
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


def on_volume_path(dv_mm3: np.ndarray) -> np.ndarray:
    """Which states of a path (volume changes in path order, the reference first) the experiment
    reaches when it prescribes the volume: the reference, and every state whose volume exceeds
    every earlier state's. Where the path turns back in volume (a snap-back), the states until it
    passes its largest volume again lie on branches unstable under volume control; the body jumps
    over them (:func:`sponge_fab.solve.inflate.snaps`)."""
    dv = np.asarray(dv_mm3, dtype=float)
    keep = np.ones(len(dv), dtype=bool)
    if len(dv) > 1:
        keep[1:] = dv[1:] > np.maximum.accumulate(dv)[:-1]
    return keep


def _first_turn(dv: np.ndarray, p: np.ndarray) -> int | None:
    """Index of the first state (at a positive pressure) after which the path leaves the
    volume-controlled path (:func:`on_volume_path`): the volume turns back there."""
    keep = on_volume_path(dv)
    leave = np.flatnonzero(keep[:-1] & ~keep[1:] & (p[:-1] > 0))
    return int(leave[0]) if len(leave) else None


def _tangents_meet(dv: np.ndarray, p: np.ndarray, slopes: np.ndarray, state: int) -> float:
    """The volume where the line of the steepest segment before ``state`` meets the line of the
    flattest segment from ``state`` on (the first local minimum of the slope); ``dv[state]`` if
    the lines meet outside the segments between them (not a knee's shape)."""
    a = int(np.argmax(slopes[:state]))
    b = state
    while b + 1 < len(slopes) and slopes[b + 1] <= slopes[b]:
        b += 1
    if not slopes[a] > slopes[b]:
        return float(dv[state])
    v = (p[b] - p[a] + slopes[a] * dv[a] - slopes[b] * dv[b]) / (slopes[a] - slopes[b])
    return float(v) if dv[a] <= v <= dv[b + 1] else float(dv[state])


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


__all__ = ["DROP", "KNEE_FRACTION", "PcrReading", "on_volume_path", "read_pcr"]
