"""The design-space map: nondimensional pcr/E against R/L for a few h/R, with the lobe number
along every curve (the analytical counterpart of the paper's Fig. 3)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sponge_fab.analytical.predict import predict
from sponge_fab.analytical.shell import critical_pressure
from sponge_fab.design import Design
from sponge_fab.design.model import DEFAULT_MODEL

DEFAULT_H_OVER_R = (0.10, 0.15, 0.25)
DEFAULT_RBAR = (0.1, 0.6)


@dataclass(frozen=True)
class MapCurve:
    """One curve of the map at fixed h/R: R/L, pcr/E, n and m per point."""

    h_over_r: float
    rbar: np.ndarray
    pbar: np.ndarray
    n: np.ndarray
    m: np.ndarray


def design_space(
    h_over_r: tuple[float, ...] = DEFAULT_H_OVER_R,
    points: int = 200,
    rbar_range: tuple[float, float] = DEFAULT_RBAR,
    d_over_r: float = 3.0,
    nu: float = 0.49995,
    model: str = DEFAULT_MODEL,
) -> list[MapCurve]:
    """Nondimensional buckling curves. With R = 1 and E = 1 the result is pcr/E directly."""
    rbar = np.linspace(*rbar_range, points)
    curves = []
    for hr in h_over_r:
        res = [critical_pressure(1.0, 1.0 / rb, hr, d_over_r, 1.0, nu, model) for rb in rbar]
        curves.append(
            MapCurve(
                hr,
                rbar,
                np.array([b.pcr_mpa for b in res]),
                np.array([b.n for b in res]),
                np.array([b.m for b in res]),
            )
        )
    return curves


def write_csv(curves: list[MapCurve], path: Path) -> None:
    """Write the map's points as CSV: h_over_R, R_over_L, pcr_over_E, n, m."""
    with path.open("w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["h_over_R", "R_over_L", "pcr_over_E", "n", "m"])
        for c in curves:
            for rb, pb, n, m in zip(c.rbar, c.pbar, c.n, c.m, strict=True):
                out.writerow([f"{c.h_over_r:g}", f"{rb:.6g}", f"{pb:.6e}", int(n), int(m)])


def lobe_changes(curve: MapCurve) -> list[tuple[float, float, int, int]]:
    """Where the curve's lobe number changes: (R/L, pcr/E, n before, n after), taken midway
    between the two sampled points that differ."""
    out = []
    for i in np.flatnonzero(np.diff(curve.n)):
        out.append(
            (
                0.5 * (curve.rbar[i] + curve.rbar[i + 1]),
                float(np.sqrt(curve.pbar[i] * curve.pbar[i + 1])),
                int(curve.n[i]),
                int(curve.n[i + 1]),
            )
        )
    return out


def plot_map(
    curves: list[MapCurve],
    path: Path,
    design: Design | None = None,
    model: str = DEFAULT_MODEL,
    points: tuple[np.ndarray, np.ndarray] | None = None,
    points_label: str = "swept points",
) -> None:
    """Draw the map to ``path`` (PNG). Every curve carries its own lobe numbers: each stretch of
    one n is labelled on the curve and each change of n is marked on it; a design's cells are
    marked with their own (R/L, pcr/E); ``points`` adds further (R/L, pcr/E) points (a sweep's
    cells)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.8), dpi=150)
    colours = plt.get_cmap("tab10")
    for k, c in enumerate(curves):
        colour = colours(k)
        ax.plot(c.rbar, c.pbar, lw=1.6, color=colour, label=f"h/R = {c.h_over_r:g}")
        edges = np.r_[0, np.flatnonzero(np.diff(c.n)) + 1, len(c.n)]
        for s, e in zip(edges[:-1], edges[1:], strict=True):
            mid = (s + e - 1) // 2
            ax.annotate(
                f"n={int(c.n[s])}",
                (c.rbar[mid], c.pbar[mid]),
                textcoords="offset points",
                xytext=(0, 6),
                ha="center",
                va="bottom",
                fontsize=8,
                color=colour,
            )
        for rb, pb, _, _ in lobe_changes(c):
            ax.plot(rb, pb, marker="o", ms=6, mfc="white", mec=colour, mew=1.5, ls="none")
    ax.plot([], [], marker="o", mfc="white", mec="0.3", ls="none", label="lobe number changes")
    if points is not None:
        ax.plot(points[0], points[1], ".", color="0.25", ms=3, alpha=0.6, label=points_label)
    if design is not None:
        for cell in predict(design, model):
            rb = design.R / design.L
            ax.plot(rb, cell.buckling.pcr_mpa / design.material.E_mpa, "k*", ms=10)
        ax.plot([], [], "k*", label=f"{design.name} cells")
    ax.set_yscale("log")
    ax.set_xlabel("R / L")
    ax.set_ylabel("$p_{cr}$ / E")
    d_over_r = f"{design.d / design.R:g}" if design is not None else "3"
    ax.set_title(
        f"Analytical design space ({model}, d/R = {d_over_r}); n = lobes in the lowest mode", fontsize=9
    )
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, which="both", alpha=0.25)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
