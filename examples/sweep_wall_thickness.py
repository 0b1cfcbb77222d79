"""Sweep the wall thickness of a published sample and plot the analytical pcr and lobe count.

Run: python examples/sweep_wall_thickness.py [OUT.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import sponge_fab

ROOT = Path(__file__).resolve().parents[1]


def sweep(h_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """pcr (kPa) and n of the L = 36 sample for each uniform wall thickness (mm)."""
    base = sponge_fab.load_design(ROOT / "templates" / "paper_L36.yaml")
    pcr, lobes = [], []
    for h in h_values:
        design = base.replace(h=float(h))
        cell = sponge_fab.predict(design)[0]
        pcr.append(cell.pcr_kpa)
        lobes.append(cell.buckling.n)
    return np.array(pcr), np.array(lobes)


def main(out: Path) -> None:
    h = np.linspace(0.8, 3.0, 45)
    pcr, n = sweep(h)
    fig, ax = plt.subplots(figsize=(6, 4))
    for lobe in np.unique(n):
        sel = n == lobe
        ax.plot(h[sel], pcr[sel], "o-", ms=3, label=f"n = {lobe}")
    ax.set_xlabel("wall thickness h (mm)")
    ax.set_ylabel("p_cr (kPa)")
    ax.set_title("paper_L36: analytical p_cr against h")
    ax.legend()
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(f"h = {h[0]:.2f}..{h[-1]:.2f} mm: pcr = {pcr[0]:.3f}..{pcr[-1]:.3f} kPa; wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("build/sweep_wall_thickness.png"))
