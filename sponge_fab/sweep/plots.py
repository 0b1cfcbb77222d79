"""A sweep's pictures: pcr and n of every cell against each varied parameter, and the analytical
design-space map with the swept cells on it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from sponge_fab.analytical.designspace import DEFAULT_H_OVER_R, design_space, plot_map
from sponge_fab.design import Design


def _column(rows: list[dict], name: str) -> np.ndarray:
    return np.array([np.nan if r.get(name) is None else float(r[name]) for r in rows])


def plot_parameters(rows: list[dict], varied: list[str], folder: Path) -> list[Path]:
    """One PNG per varied key: pcr (analytical, FE, nonlinear FE where computed) and n of each cell
    against the key."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for key in varied:
        x = _column(ok, f"var_{key}")
        fig, (ax_p, ax_n) = plt.subplots(1, 2, figsize=(9, 3.6), dpi=110)
        for col, marker, label in (
            ("analytical_pcr_kpa", "o", "analytical"),
            ("fe_pcr_kpa", "x", "FE"),
            ("nl_pcr_kpa", "+", "nonlinear FE"),
        ):
            y = _column(ok, col)
            if np.isfinite(y).any():
                ax_p.plot(x, y, marker, ms=3, alpha=0.6, label=label)
        for col, marker, label in (
            ("analytical_n", "o", "analytical"),
            ("fe_n", "x", "FE"),
            ("nl_n", "+", "nonlinear FE"),
        ):
            y = _column(ok, col)
            if np.isfinite(y).any():
                ax_n.plot(x, y, marker, ms=3, alpha=0.6, label=label)
        unit = "kPa" if key == "E" else "mm"
        for ax in (ax_p, ax_n):
            ax.set_xlabel(f"{key} ({unit})")
            ax.legend(fontsize=8)
        ax_p.set_yscale("log")
        ax_p.set_ylabel("pcr of each cell (kPa)")
        ax_n.yaxis.get_major_locator().set_params(integer=True)
        ax_n.set_ylabel("lobes n")
        fig.suptitle(f"{len(ok)} cell results of {len({r['point'] for r in ok})} points", fontsize=9)
        fig.tight_layout()
        path = folder / f"pcr_n_vs_{_slug(key)}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def plot_design_space(rows: list[dict], base: Design, folder: Path) -> Path:
    """The analytical map (d/R and nu of the base) with every swept cell's (R/L, pcr/E)."""
    ok = [r for r in rows if r["status"] == "ok" and r.get("analytical_pcr_kpa") is not None]
    rbar = _column(ok, "R_mm") / _column(ok, "L_mm")
    pbar = _column(ok, "analytical_pcr_kpa") / _column(ok, "E_kpa")
    curves = design_space(
        DEFAULT_H_OVER_R, points=200, d_over_r=base.d / base.R, nu=base.material.nu, model=base.model
    )
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "design_space.png"
    plot_map(
        curves,
        path,
        model=base.model,
        points=(rbar, pbar),
        points_label=f"swept cells ({len(ok)}), analytical",
    )
    return path


def _slug(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", key).strip("_")
