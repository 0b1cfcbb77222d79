"""Whether the states around a snap-back are rest states: the eigenvalues of the inflation's
condensed tangent nearest zero, at fixed pressure and at fixed volume (restricted to the
displacements du with dV/du . du = 0), at every state a jump landed on (``PathPoint.jumped``) and
at every turning state (the last state before the volume turns back). A state the experiment can
rest in, under volume control, has none negative at fixed volume; a fold in volume has one near
zero. Not a test: one ``inflate`` run (the command's defaults) with a check after the states
named; prints one line per state checked.

    python3 validate/jump_stability.py DESIGN.yaml [--to-pressure KPA | --to-volume ML] [--fidelity coarse]
        [--periodic] [--imperfection FRACTION]

The eigenvalues are those of the tangent on the displacement coefficients (the element pressures
condensed out, Euclidean metric: their signs, not their sizes, carry over to the mass metric), by
Lanczos on its inverse through the problem's own factorisation (4 nearest zero, ARPACK;
`inflate.tangent_modes`, which the jump uses to test where it lands). The
check refactorises the tangent at the state, so the next step's first chord uses that
factorisation: the path's iteration counts may differ from a run without it, its states do not.
Measured on the walled gripper (docs/inflate.md, "The gripper past its snap-backs").
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sponge_fab.choices import IMPERFECTION_H  # noqa: E402
from sponge_fab.design import load_design  # noqa: E402
from sponge_fab.solve import inflate as inf  # noqa: E402

NEAREST = 4  # eigenvalues nearest zero


def nearest_eigenvalues(problem: inf.InflationProblem) -> tuple[list[float], list[float]]:
    """(at fixed pressure, at fixed volume): the NEAREST eigenvalues of the tangent at the
    problem's state nearest zero, ascending (:func:`sponge_fab.solve.inflate.tangent_modes`)."""
    at_p, _ = inf.tangent_modes(problem, NEAREST, fixed_volume=False)
    at_v, _ = inf.tangent_modes(problem, NEAREST, fixed_volume=True, refactorise=False)  # same state
    return at_p, at_v


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("design", type=Path)
    ap.add_argument("--to-pressure", type=float, default=None, help="kPa (default: the command's path end)")
    ap.add_argument("--to-volume", type=float, default=None, help="ml (default: the command's path end)")
    ap.add_argument("--fidelity", default="coarse")
    ap.add_argument("--periodic", action="store_true", help="the 2 x 2 periodic cell")
    ap.add_argument("--imperfection", type=float, default=IMPERFECTION_H, help="fraction of h")
    args = ap.parse_args()
    design = load_design(args.design)
    previous: dict = {}

    def report(label: str, problem: inf.InflationProblem, point: inf.PathPoint) -> None:
        t0 = time.perf_counter()
        at_p, at_v = nearest_eigenvalues(problem)
        verdict = "stable at fixed volume" if at_v[0] > 0 else "NOT stable at fixed volume"
        print(
            f"{label}: dV {point.dv_mm3:.1f} mm3, p {point.p_kpa:.4f} kPa; nearest zero at fixed "
            f"pressure {', '.join(f'{e:.3g}' for e in at_p)}; at fixed volume "
            f"{', '.join(f'{e:.3g}' for e in at_v)}: {verdict} ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )

    def on_step(k: int, point: inf.PathPoint, problem: inf.InflationProblem) -> None:
        top = previous.get("top", -1.0)
        if previous and not point.jumped and point.dv_mm3 < previous["point"].dv_mm3 >= top:
            # the volume has just turned back: check the state before (kept below)
            now = problem.state.vec.CreateVector()
            now.data = problem.state.vec
            p_now = problem.p_mpa
            problem.state.vec.data = previous["vec"]
            problem.pressure.Set(previous["point"].p_mpa)
            report(f"turn before state {k}", problem, previous["point"])
            problem.state.vec.data = now
            problem.pressure.Set(p_now)
        if point.jumped:
            report(f"state {k}, landed by a jump", problem, point)
        vec = previous["vec"] if "vec" in previous else problem.state.vec.CreateVector()
        vec.data = problem.state.vec
        previous.update(point=point, vec=vec, top=max(top, point.dv_mm3))

    to_p = None if args.to_pressure is None else args.to_pressure / 1000.0
    result = inf.inflate(
        design,
        fidelity=args.fidelity,
        periodic=args.periodic,
        to_pressure_mpa=to_p,
        to_volume_mm3=None if args.to_volume is None else 1000.0 * args.to_volume,
        imperfection_h=args.imperfection,
        on_step=on_step,
    )
    print(f"{design.name}: {len(result.points)} states, stopped: {result.stopped or 'no'}")


if __name__ == "__main__":
    main()
