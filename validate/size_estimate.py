"""The FE size estimate (sponge_fab.mesh.budget) against real meshes: for the bundled templates,
the shell model at each fidelity and the solid model at coarse, walled and periodic, the
estimated and the real number of unknowns (``fes.ndof`` of the space, before any assembly) and
their ratio. The constants in budget.py are fitted to this table.

Usage: ``python validate/size_estimate.py [--levels coarse,default] [--solid-levels coarse]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from sponge_fab.design import load_design
from sponge_fab.mesh.budget import estimate_unknowns, mesh_unknowns

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = ("paper_L46", "paper_L36", "paper_L25", "gripper4x2", "fluidic2x1")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="coarse,default,fine")
    ap.add_argument("--solid-levels", default="coarse")
    args = ap.parse_args()
    rows = []
    cases = [("shell", lv) for lv in args.levels.split(",")] + [
        ("solid", lv) for lv in args.solid_levels.split(",") if lv
    ]
    print("| template | model | fidelity | periodic | estimate | real | ratio | mesh (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in TEMPLATES:
        design = load_design(ROOT / "templates" / f"{name}.yaml")
        for model, level in cases:
            for periodic in (False, True):
                est = estimate_unknowns(design, model, level, periodic)
                t0 = time.perf_counter()
                real = mesh_unknowns(design, model, level, periodic)
                secs = time.perf_counter() - t0
                rows.append(
                    dict(
                        template=name,
                        model=model,
                        fidelity=level,
                        periodic=periodic,
                        estimate=est,
                        real=real,
                        ratio=est / real,
                    )
                )
                print(
                    f"| {name} | {model} | {level} | {periodic} | {est} | {real} | {est / real:.3f} | "
                    f"{secs:.1f} |",
                    flush=True,
                )
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
