"""Shell and solid FE on the three published 4 x 4 samples, both load kinds (issue 12's table).

Each sample (side walls fixed) is solved by the shell model (default mesh) and the solid model
(coarse mesh: converged to 0.05 % against the default mesh on L36) under a follower and a dead
cavity pressure, without the refinement run (its evidence is in docs/fe.md). Writes
``validate/published_models.yaml`` and prints a Markdown table with the measured pcr beside it.

    python3 validate/published_models.py            # 12 runs, about half an hour
"""

from __future__ import annotations

import time
from pathlib import Path

import yaml

from sponge_fab.design import load_design
from sponge_fab.solve.analyse import analyse

ROOT = Path(__file__).resolve().parents[1]
FIDELITY = {"shell": "default", "solid": "coarse"}


def main() -> None:
    published = yaml.safe_load((ROOT / "validate" / "published.yaml").read_text())["samples"]
    rows = []
    for sample in published:
        design = load_design(ROOT / "templates" / sample["template"])
        for model in ("shell", "solid"):
            for load in ("follower", "dead"):
                t0 = time.perf_counter()
                res, _ = analyse(design, FIDELITY[model], model=model, load=load, mesh_check="off")
                row = {
                    "sample": sample["id"],
                    "model": model,
                    "load": load,
                    "fidelity": FIDELITY[model],
                    "pcr_kpa": round(res.pcr_kpa, 4),
                    "n": res.modes[0].n,
                    "pattern": res.array_pattern,
                    "unreached": len(res.unreached),
                    "dofs": res.dofs,
                    "seconds": round(time.perf_counter() - t0, 1),
                    "measured_kpa": sample["pcr_experiment"],
                    "paper_fe_kpa": sample["pcr_fe"],
                }
                print(row, flush=True)
                rows.append(row)
    out = ROOT / "validate" / "published_models.yaml"
    out.write_text(yaml.safe_dump({"rows": rows}, sort_keys=False))
    print("\n| sample | model | load | pcr (kPa) | n | pattern | vs measured | DOFs | time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        diff = 100 * (r["pcr_kpa"] / r["measured_kpa"] - 1)
        print(
            f"| {r['sample']} | {r['model']} | {r['load']} | {r['pcr_kpa']:.3f} | {r['n']} | "
            f"{r['pattern']} | {diff:+.1f} % | {r['dofs']:,} | {r['seconds']:.0f} s |"
        )


if __name__ == "__main__":
    main()
