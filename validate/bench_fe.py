"""Benchmark of the FE validation: the published 4x4 samples (side walls fixed) and the periodic
2x2 supercell, with DOFs and wall times on this machine. Not a test: prints a table.

    python3 validate/bench_fe.py [--fidelity coarse|default|fine] [--only L36] [--no-periodic]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

from sponge_fab.design import load_design
from sponge_fab.solve import analyse
from sponge_fab.solve.model import run_model

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fidelity", default="default")
    ap.add_argument("--only", default=None)
    ap.add_argument("--no-periodic", action="store_true")
    ap.add_argument("--no-convergence", action="store_true")
    ap.add_argument("--dead-load", action="store_true", help="also compare with a dead pressure")
    args = ap.parse_args()
    pub = yaml.safe_load((ROOT / "validate" / "published.yaml").read_text())
    rows = []
    for s in pub["samples"]:
        if args.only and s["id"] != args.only:
            continue
        design = load_design(ROOT / "templates" / s["template"])
        t0 = time.perf_counter()
        res, _ = analyse(design, fidelity=args.fidelity, convergence=not args.no_convergence)
        wall = time.perf_counter() - t0
        rows.append((s, res, wall))
        m1 = res.modes[0]
        print(f"{s['id']}: pcr FE {m1.pcr_kpa:.3f} kPa (published FE {s['pcr_fe']}, measured "
              f"{s['pcr_experiment']}), n = {m1.n} (published {s['n']}), pattern {m1.pattern} "
              f"(published {s['pattern']}), array pattern {res.array_pattern} ({res.group_modes} modes "
              f"within 2 %), dofs {res.dofs}, wall {wall:.1f} s, timings "
              f"{ {k: round(v, 1) for k, v in res.timings_s.items()} }", flush=True)
        for k, m in enumerate(res.modes):
            print(f"    mode {k + 1}: {m.pcr_kpa:.4f} kPa n = {m.n} {m.pattern} cells {len(m.cells)}")
        for note in res.notes:
            print("    note:", note)
        if res.convergence:
            c = res.convergence
            print(f"    convergence: {c.pcr_kpa:.4f} ({c.dofs}) -> {c.refined_pcr_kpa:.4f} "
                  f"({c.refined_dofs}) {100 * c.rel_diff:+.2f} %")
    if args.dead_load:
        for s in pub["samples"]:
            if args.only and s["id"] != args.only:
                continue
            design = load_design(ROOT / "templates" / s["template"])
            fol, dead = (run_model(design, args.fidelity, n_modes=2, follower=f) for f in (True, False))
            p_f, p_d = fol.solution.pcr_mpa[0] * 1e3, dead.solution.pcr_mpa[0] * 1e3
            print(f"{s['id']}: follower {p_f:.4f} kPa, dead load {p_d:.4f} kPa: load-stiffness term "
                  f"changes pcr by {100 * (p_d / p_f - 1):+.1f} %", flush=True)
    if not args.no_periodic:
        design = load_design(ROOT / "templates" / "paper_L36.yaml")
        t0 = time.perf_counter()
        res, _ = analyse(design, fidelity=args.fidelity, periodic=True, convergence=False)
        print(f"periodic 2x2 (L36): pcr {res.pcr_kpa:.3f} kPa, n = {res.modes[0].n}, "
              f"{res.pattern}, dofs {res.dofs}, wall {time.perf_counter() - t0:.1f} s")
        for k, m in enumerate(res.modes):
            print(f"    mode {k + 1}: {m.pcr_kpa:.4f} kPa n = {m.n} {m.pattern} cells {len(m.cells)}")
    print("\n| sample | pcr FE (kPa) | published FE | measured | n (pub.) | mode-1 pattern "
          "| group pattern (pub.) | dofs | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for s, res, wall in rows:
        m1 = res.modes[0]
        print(f"| {s['id']} | {m1.pcr_kpa:.3f} | {s['pcr_fe']} | {s['pcr_experiment']} | {m1.n} ({s['n']}) "
              f"| {m1.pattern} | {res.array_pattern} ({s['pattern']}) | {res.dofs} | {wall:.0f} |")


if __name__ == "__main__":
    main()
