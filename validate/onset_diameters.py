"""How each pore's predicted contact onset moves with the object's diameter, read from the
outputs of one ``sponge-fab inflate`` run (no new solve): ``pores.csv`` (each pore's inscribed
width at mid-height per state) and ``pv.csv`` (which states lie on the volume-controlled path).
The onset rule is the command's own (``sponge_fab.solve.pores.contact_onset`` along the
volume-controlled path, docs/inflate.md), so a diameter given in the design reads the same
onset as ``inflate.json``. Not a test: prints a Markdown table, one row per pore, one column per
diameter ("–": the path does not narrow the pore that far).

    python3 validate/onset_diameters.py OUT [--diameters 4,6.35,8,10,12,14,16]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sponge_fab.solve.pores import contact_onset  # noqa: E402


def read_run(out: Path) -> tuple[np.ndarray, dict[tuple[int, int], np.ndarray], np.ndarray]:
    """(pressure per state in kPa, inscribed width per pore and state in mm, volume-controlled
    mask per state) from the run's CSV files."""
    with (out / "pv.csv").open() as fh:
        pv = list(csv.DictReader(fh))
    p_kpa = np.array([float(r["p_kpa"]) for r in pv])
    keep = np.array([r["volume_controlled"] == "1" for r in pv])
    widths: dict[tuple[int, int], list[float]] = {}
    with (out / "pores.csv").open() as fh:
        for r in csv.DictReader(fh):
            widths.setdefault((int(r["row"]), int(r["col"])), []).append(float(r["inscribed_mm"]))
    inscribed = {cell: np.array(w) for cell, w in widths.items()}
    for cell, w in inscribed.items():
        if len(w) != len(p_kpa):
            raise SystemExit(f"{out}: pore {cell} has {len(w)} states in pores.csv, pv.csv has {len(p_kpa)}")
    return p_kpa, inscribed, keep


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path, help="an inflate output folder (pv.csv, pores.csv)")
    ap.add_argument("--diameters", default="4,6.35,8,10,12,14,16", help="object diameters (mm)")
    args = ap.parse_args()
    diameters = [float(x) for x in args.diameters.split(",")]
    p_kpa, inscribed, keep = read_run(args.out)
    print(
        f"{args.out}: {len(p_kpa)} states, {int(keep.sum())} on the volume-controlled path, "
        f"up to {p_kpa[keep].max():.3f} kPa\n"
    )
    print(
        "| pore (row, col) | rest width (mm) | smallest width on the path (mm) | "
        + " | ".join(f"{d:g} mm" for d in diameters)
        + " |"
    )
    print("|---|---|---|" + "---|" * len(diameters))
    for cell in sorted(inscribed):
        w = inscribed[cell]
        onsets = [contact_onset(p_kpa[keep], w[keep], d) for d in diameters]
        shown = " | ".join("–" if x is None else f"{x:.3f}" for x in onsets)
        print(f"| {cell} | {w[0]:.2f} | {w[keep].min():.2f} | {shown} |")


if __name__ == "__main__":
    main()
