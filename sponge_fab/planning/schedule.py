"""Two-fluid mixing schedule: how long to hold each pressure state so that the dispensed mixture
has a chosen concentration of fluid 2.

Two cells carry a tube each. Channel 1 is the cell whose tube pinches shut at the higher pressure
(flow q1), channel 2 the other (flow q2). One inlet pressure gives three states:
(i) both tubes closed, p above channel 1's pinch; (ii) only fluid 1 flows, p between the two
pinch pressures; (iii) both flow, p below channel 2's pinch. With ``t1`` the time in (ii) and ``t2``
the time in (iii), the concentration of fluid 2 is ``eta = q2 t2 / (q1 (t1 + t2) + q2 t2)`` and the
time ratio ``T = t2 / (t1 + t2)``, so ``T = eta q1 / (q2 (1 - eta))``: T = 1 (both open all the
time) gives the largest ``eta = q2 / (q1 + q2)``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from sponge_fab.analytical import predict
from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.planning.margin import Margin, model_margin
from sponge_fab.planning.windows import MIN_WINDOW_REL, Band, Hold, cell_grasp

# State (i) is held this fraction above the highest pressure at which tube 1 may still be open.
CLOSE_HEADROOM = 0.2
STATES = ("both closed", "fluid 1 only", "both open")


def max_ratio(q1: float, q2: float) -> float:
    """Largest reachable concentration of fluid 2, q2 / (q1 + q2) (both tubes open all the time)."""
    return q2 / (q1 + q2)


def time_ratio(eta: float, q1: float, q2: float) -> float:
    """T = t2 / (t1 + t2) that gives concentration ``eta`` of fluid 2; DesignError when unreachable."""
    top = max_ratio(q1, q2)
    if not (0.0 <= eta <= top * (1 + 1e-12)) or math.isnan(eta):
        raise DesignError(
            f"--ratio = {eta:g}: must lie in [0, {top:.4g}] for q1 = {q1:g} and q2 = {q2:g} mL/s "
            "(q2 / (q1 + q2) is reached with both tubes open all the time)"
        )
    return min(eta * q1 / (q2 * (1.0 - eta)), 1.0) if eta < top else 1.0


def concentration(t1_s: float, t2_s: float, q1: float, q2: float) -> float:
    """eta = q2 t2 / (q1 (t1 + t2) + q2 t2): fraction of fluid 2 dispensed in t1 (ii) + t2 (iii)."""
    return q2 * t2_s / (q1 * (t1_s + t2_s) + q2 * t2_s)


@dataclass(frozen=True)
class Channel:
    """One tubed cell: position, flow (mL/s) and its pinch pressure."""

    row: int
    col: int
    flow_ml_s: float
    pinch: Hold


@dataclass(frozen=True)
class Setpoints:
    """The pressure (kPa) held in each state, and the band each must lie in."""

    closed_kpa: float
    f1_only_kpa: float
    both_open_kpa: float
    f1_only_band: Band
    both_open_below_kpa: float
    closed_above_kpa: float


@dataclass(frozen=True)
class Schedule:
    """A mixing schedule: concentration, time ratio, state durations (s) and set-points."""

    ratio: float
    T: float
    t1_s: float
    t2_s: float
    ch1: Channel
    ch2: Channel
    setpoints: Setpoints
    margin: Margin
    warnings: tuple[str, ...]

    @property
    def total_time_s(self) -> float:
        return self.t1_s + self.t2_s

    @property
    def volumes_ml(self) -> tuple[float, float]:
        """Volumes (mL) of fluid 1 and fluid 2 dispensed."""
        return self.ch1.flow_ml_s * self.total_time_s, self.ch2.flow_ml_s * self.t2_s

    def program(self) -> list[tuple[float, float, str]]:
        """Breakpoints (time s, pressure kPa, state) of the piecewise-constant pressure program:
        closed, (ii) for t1, (iii) for t2, closed; a repeated time is an instantaneous step."""
        sp = self.setpoints
        rows = [(0.0, sp.closed_kpa, STATES[0])]
        t = 0.0
        steps = ((self.t1_s, sp.f1_only_kpa, STATES[1]), (self.t2_s, sp.both_open_kpa, STATES[2]))
        for dur, p, state in steps:
            if dur > 0:
                rows += [(t, p, state), (t + dur, p, state)]
                t += dur
        rows.append((t, sp.closed_kpa, STATES[0]))
        return rows

    def as_dict(self) -> dict:
        v1, v2 = self.volumes_ml
        sp = self.setpoints
        return {
            "ratio": self.ratio,
            "T": self.T,
            "t1_s": self.t1_s,
            "t2_s": self.t2_s,
            "total_time_s": self.total_time_s,
            "volume_f1_ml": v1,
            "volume_f2_ml": v2,
            "q1_ml_s": self.ch1.flow_ml_s,
            "q2_ml_s": self.ch2.flow_ml_s,
            "ratio_max": max_ratio(self.ch1.flow_ml_s, self.ch2.flow_ml_s),
            "channel_1": {"row": self.ch1.row, "col": self.ch1.col, "pinch_kpa": self.ch1.pinch.kpa},
            "channel_2": {"row": self.ch2.row, "col": self.ch2.col, "pinch_kpa": self.ch2.pinch.kpa},
            "pinch_source": ", ".join(dict.fromkeys((self.ch1.pinch.source, self.ch2.pinch.source))),
            "setpoints_kpa": {
                "both_closed": round(sp.closed_kpa, 6),
                "fluid_1_only": round(sp.f1_only_kpa, 6),
                "both_open": round(sp.both_open_kpa, 6),
            },
            "program": [{"time_s": t, "pressure_kpa": round(p, 6), "state": s} for t, p, s in self.program()],
            "warnings": list(self.warnings),
        }


def channels(
    design: Design,
    margin: Margin,
    model: str | None = None,
    onsets: dict[tuple[int, int], float] | None = None,
) -> tuple[Channel, Channel]:
    """Channel 1 (higher pinch) and channel 2 (lower pinch): the two cells with a non-zero flow.
    ``onsets``: predicted pinch onsets (kPa by cell) where no measured pinch is given."""
    act = design.actuation
    if act is None or act.flow is None:
        raise DesignError("actuation.flow: a mixing schedule needs the flow rate (mL/s) of each tube")
    cells = predict(design, model)
    pinch = cell_grasp(design, cells, margin, onsets)
    if pinch is None:
        raise DesignError(
            "actuation.grasp: a mixing schedule needs each tube's pinch pressure "
            "(actuation.grasp, measured, actuation.grasp_ratio, or predicted onsets: --onsets)"
        )
    tubed = [c for c in cells if (act.flow_ml_s(c.row, c.col) or 0.0) > 0]
    if len(tubed) != 2:
        raise DesignError(
            f"actuation.flow: a two-fluid schedule needs exactly two cells with a flow > 0; "
            f"this design has {len(tubed)}"
        )
    ch = sorted(
        (Channel(c.row, c.col, act.flow_ml_s(c.row, c.col) or 0.0, pinch[(c.row, c.col)]) for c in tubed),
        key=lambda c: -c.pinch.kpa,
    )
    return ch[0], ch[1]


def setpoints(ch1: Channel, ch2: Channel) -> Setpoints:
    """Set-points in the middle of each state's band; DesignError when state (ii) does not exist."""
    band = Band(ch2.pinch.band.hi_kpa, ch1.pinch.band.lo_kpa)
    if band.hi_kpa <= band.lo_kpa:
        raise DesignError(
            f"actuation.grasp: the pinch pressures of cell ({ch2.row},{ch2.col}) (up to "
            f"{band.lo_kpa:.3g} kPa) and cell ({ch1.row},{ch1.col}) (from {band.hi_kpa:.3g} kPa) overlap: "
            "no pressure closes one tube and leaves the other open"
        )
    return Setpoints(
        closed_kpa=ch1.pinch.band.hi_kpa * (1 + CLOSE_HEADROOM),
        f1_only_kpa=0.5 * (band.lo_kpa + band.hi_kpa),
        both_open_kpa=0.5 * ch2.pinch.band.lo_kpa,
        f1_only_band=band,
        both_open_below_kpa=ch2.pinch.band.lo_kpa,
        closed_above_kpa=ch1.pinch.band.hi_kpa,
    )


def mixing_schedule(
    design: Design,
    ratio: float,
    volume_ml: float | None = None,
    total_time_s: float | None = None,
    model: str | None = None,
    onsets: dict[tuple[int, int], float] | None = None,
) -> Schedule:
    """The schedule giving concentration ``ratio`` of fluid 2, for a total dispensed volume (mL) or a
    total flow time (s) (exactly one). ``onsets``: predicted pinch onsets (kPa by cell) for tubes
    without a measured pinch pressure. Raises :class:`DesignError` for unreachable requests."""
    if volume_ml is not None and total_time_s is not None:
        raise DesignError("--volume and --time: give one of them, not both (the other follows)")
    if volume_ml is None and total_time_s is None:
        raise DesignError("give the batch size: --volume ML (total dispensed) or --time S (total flow time)")
    for name, v in (("--volume", volume_ml), ("--time", total_time_s)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise DesignError(f"{name} = {v:g}: must be positive and finite")
    margin = model_margin(model or design.model)
    ch1, ch2 = channels(design, margin, model, onsets)
    q1, q2 = ch1.flow_ml_s, ch2.flow_ml_s
    T = time_ratio(ratio, q1, q2)
    total = total_time_s if total_time_s is not None else float(volume_ml or 0.0) / (q1 + q2 * T)
    t2 = T * total
    sp = setpoints(ch1, ch2)
    warnings = []
    if not sp.f1_only_band.selective:
        warnings.append(
            f"state (ii) band {sp.f1_only_band.lo_kpa:.3f}-{sp.f1_only_band.hi_kpa:.3f} kPa is "
            f"narrow (upper < {1 + MIN_WINDOW_REL:g} x lower): hold the pressure tightly"
        )
    return Schedule(ratio, T, total - t2, t2, ch1, ch2, sp, margin, tuple(warnings))


def write_program_csv(schedule: Schedule, path: Path) -> None:
    """The pressure program as CSV: time_s, pressure_kpa, state (one row per breakpoint)."""
    with path.open("w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["time_s", "pressure_kpa", "state"])
        for t, p, s in schedule.program():
            out.writerow([f"{t:.6g}", f"{p:.6g}", s])


def plot_program(schedule: Schedule, path: Path, title: str = "") -> None:
    """Draw the pressure program with the two pinch pressures (PNG)."""
    from matplotlib.figure import Figure

    prog = schedule.program()
    fig = Figure(figsize=(7, 4), dpi=120)
    ax = fig.subplots()
    ax.plot([t for t, _, _ in prog], [p for _, p, _ in prog], lw=2, color="k", label="set-point")
    for ch, style in ((schedule.ch1, "--"), (schedule.ch2, ":")):
        ax.axhline(
            ch.pinch.kpa,
            ls=style,
            color="tab:red",
            label=f"pinch of cell ({ch.row},{ch.col}), {ch.flow_ml_s:g} mL/s: {ch.pinch.kpa:.2f} kPa",
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("pressure (kPa)")
    ax.set_ylim(bottom=0)
    ax.set_title(
        title or f"mixing schedule: eta = {100 * schedule.ratio:.3g} %, T = {schedule.T:.3f}", fontsize=9
    )
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path)
