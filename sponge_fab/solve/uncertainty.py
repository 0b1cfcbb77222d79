"""Model uncertainty: how far the shell model's pcr lies from the solid model's.

Measured on the design when both models ran (:func:`model_uncertainty` with both results), else
read off the stored h/R sweep (``sponge_fab/data/model_uncertainty.yaml``: periodic 2 x 2 cells of
paper_L36 with the wall thickness varied, both models at coarse fidelity, follower load; made by
``python3 validate/sweep_model.py``).
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from sponge_fab.design import Design
from sponge_fab.solve.result import FEResult


@cache
def sweep() -> dict:
    """The stored sweep: ``{"L", "R", "load", "points": [{"h_over_R", "shell_kpa", "solid_kpa", ...}]}``."""
    text = resources.files("sponge_fab").joinpath("data/model_uncertainty.yaml").read_text()
    return yaml.safe_load(text)


def shell_over_solid(h_over_r: float) -> tuple[float, bool]:
    """Shell / solid pcr ratio at ``h_over_r`` interpolated in the sweep, and whether ``h_over_r``
    lies inside the swept range (outside it the nearest end value is returned)."""
    pts = sorted(sweep()["points"], key=lambda p: p["h_over_R"])
    x = np.array([p["h_over_R"] for p in pts])
    y = np.array([p["shell_kpa"] / p["solid_kpa"] for p in pts])
    inside = bool(x[0] <= h_over_r <= x[-1])
    return float(np.interp(h_over_r, x, y)), inside


def signed_percent(fraction: float) -> str:
    """``fraction`` as a signed percentage to 0.1 %: ``-0.00045`` is ``+0.0 %``, not ``-0.0 %``."""
    return f"{round(100.0 * fraction, 1) + 0.0:+.1f} %"


def model_uncertainty(design: Design, shell: FEResult | None = None, solid: FEResult | None = None) -> str:
    """One line for the build report: the shell-solid difference of pcr (measured on ``design`` when
    both results are given, else from the sweep at the design's thinnest and thickest wall)."""
    if shell is not None and solid is not None:
        diff = shell.pcr_kpa / solid.pcr_kpa - 1.0
        return (
            f"model uncertainty (measured on this design, {solid.supports}, {solid.load} load): shell "
            f"{shell.pcr_kpa:.3f} kPa vs solid {solid.pcr_kpa:.3f} kPa, shell {signed_percent(diff)}"
        )
    data = sweep()
    hs = sorted({h for row in design.h for h in row})
    parts = []
    outside = False
    for h in (hs[0], hs[-1]) if len(hs) > 1 else hs:
        ratio, inside = shell_over_solid(h / design.R)
        outside |= not inside
        parts.append(f"{signed_percent(ratio - 1)} at h/R = {h / design.R:.3f}")
    note = " (outside the swept h/R range: nearest end value)" if outside else ""
    return (
        f"model uncertainty (from the h/R sweep, periodic cell, L = {data['L']:g} mm, {data['load']} "
        f"load): shell vs solid pcr " + ", ".join(parts) + note
    )


def plot_sweep(path: Path) -> None:
    """The sweep as a figure: pcr of both models and their ratio against h/R."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = sorted(sweep()["points"], key=lambda p: p["h_over_R"])
    x = [p["h_over_R"] for p in pts]
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax.plot(x, [p["shell_kpa"] for p in pts], "o-", label="shell (HHJ)")
    ax.plot(x, [p["solid_kpa"] for p in pts], "s-", label="solid (P3/P1 tets)")
    ax.set_yscale("log")
    ax.set_xlabel("h / R")
    ax.set_ylabel("pcr (kPa)")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ax2.plot(x, [100 * (p["shell_kpa"] / p["solid_kpa"] - 1) for p in pts], "o-")
    ax2.axhline(0, color="0.5", lw=0.8)
    ax2.set_xlabel("h / R")
    ax2.set_ylabel("shell / solid - 1 (%)")
    ax2.grid(True, alpha=0.3)
    data = sweep()
    fig.suptitle(
        f"shell vs solid, periodic 2x2 cell, L = {data['L']:g} mm, R = {data['R']:g} mm, {data['load']} load"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
