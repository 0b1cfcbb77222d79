"""Mesh ladder of the shell FE: mode-1 pcr of each template at every mesh level, the observed
order, the Richardson extrapolation, and how much of the change from the next coarser mesh the
chosen mesh's remaining error is (the measurement behind the default mesh check, docs/fe.md).

    python3 validate/mesh_ladder.py [--designs paper_L36,...] [--periodic-too] [--levels ...]

For each design and level: mode 1 from a window whose shift is proved below it (a Cholesky
factorisation), one mode (the mesh check's solve). The order p is fitted to the last three levels
with h ~ dofs^(-1/2) (``sponge_fab.solve.output.observed_rate``), the extrapolated pcr is the
finest plus d2 h2^p / (h1^p - h2^p), and e(level) / change(coarser -> level) is printed for
coarse and default: the mesh check's bound holds while it is below 1. A few minutes on 2 cores
(the 4 x 4 samples' fine meshes take 30-40 s each).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sponge_fab.analytical import predict  # noqa: E402
from sponge_fab.design import load_design  # noqa: E402
from sponge_fab.solve.analyse import FIRST_SHIFTS  # noqa: E402
from sponge_fab.solve.model import build_model  # noqa: E402
from sponge_fab.solve.output import observed_rate  # noqa: E402

LEVELS = ("draft", "coarse", "default", "fine", "extra-fine")


def mode1(design, level: str, periodic: bool) -> tuple[int, float]:
    """(dofs, mode-1 pcr in kPa) at ``level``."""
    run = build_model(design, level, periodic, True)
    p0 = min(c.pcr_kpa for c in predict(design)) / 1000.0
    run.first_window([f * p0 for f in FIRST_SHIFTS], 1)
    return run.ndof, 1000.0 * float(run.pcr_mpa[0])


def extrapolate(levels: list[tuple[int, float]], p: float) -> float:
    (_, _), (n1, p1), (n2, p2) = levels[-3:]
    h1, h2 = n1**-0.5, n2**-0.5
    return p2 + (p2 - p1) * h2**p / (h1**p - h2**p)


def ratio(got: dict, exact: float, chosen: str, coarser: str) -> str:
    """e(chosen) / change(coarser -> chosen), with both relative values."""
    if chosen not in got or coarser not in got:
        return "-"
    e = abs(exact - got[chosen][1]) / exact
    change = abs(got[chosen][1] - got[coarser][1]) / got[chosen][1]
    return f"{e / change:.2f} ({100 * e:.2f} % / {100 * change:.2f} %)"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--designs", default="paper_L46,paper_L36,paper_L25,gripper4x2,fluidic2x1")
    ap.add_argument("--levels", default="draft,coarse,default,fine", help=f"of {', '.join(LEVELS)}")
    ap.add_argument(
        "--periodic-too", action="store_true", help="also the periodic 2 x 2 cell (to extra-fine)"
    )
    args = ap.parse_args()
    cases = [(name, False, args.levels.split(",")) for name in args.designs.split(",")]
    if args.periodic_too:
        cases += [(name, True, list(LEVELS)) for name in args.designs.split(",") if name.startswith("paper_")]
    print(
        "| design | supports | "
        + " | ".join(LEVELS)
        + " | order p | extrapolated (kPa) | e(coarse) / change(draft -> coarse) "
        "| e(default) / change(coarse -> default) |"
    )
    print("|---" * (len(LEVELS) + 6) + "|")
    for name, periodic, levels in cases:
        design = load_design(ROOT / "templates" / f"{name}.yaml")
        got = {}
        for level in levels:
            dofs, pcr = mode1(design, level, periodic)
            got[level] = (dofs, pcr)
        ladder = [got[level] for level in LEVELS if level in got]
        p = observed_rate(ladder)
        exact = extrapolate(ladder, p) if p is not None else float("nan")

        cells = " | ".join(f"{got[lv][1]:.4f} ({got[lv][0]})" if lv in got else "-" for lv in LEVELS)
        print(
            f"| {name} | {'periodic 2x2' if periodic else 'walls'} | {cells} | "
            f"{'-' if p is None else f'{p:.2f}'} | {exact:.4f} | {ratio(got, exact, 'coarse', 'draft')} | "
            f"{ratio(got, exact, 'default', 'coarse')} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
