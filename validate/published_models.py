"""Shell and solid FE on the three published 4 x 4 samples, both load kinds (issue 12's table).

Each sample (side walls fixed) is solved by the shell model (default mesh) and the solid model
(coarse mesh: converged to 0.05 % against the default mesh on L36) under a follower and a dead
cavity pressure, without the refinement run (its evidence is in docs/fe.md). Writes
``validate/published_models.yaml`` and prints a Markdown table with the measured pcr beside it.

    python3 validate/published_models.py            # 12 runs, about half an hour
"""

from __future__ import annotations

import time

from _published import relative, row, samples, table, write

from sponge_fab.solve.analyse import analyse

FIDELITY = {"shell": "default", "solid": "coarse"}


def main() -> None:
    rows = []
    for sample, design in samples():
        for model in ("shell", "solid"):
            for load in ("follower", "dead"):
                t0 = time.perf_counter()
                res, _ = analyse(design, FIDELITY[model], model=model, load=load, mesh_check="off")
                head = {"model": model, "load": load, "fidelity": FIDELITY[model]}
                rows.append(row(sample, res, t0, head))
    write(rows, "published_models.yaml")
    table(
        ["sample", "model", "load", "pcr (kPa)", "n", "pattern", "vs measured", "DOFs", "time"],
        (
            [
                r["sample"],
                r["model"],
                r["load"],
                f"{r['pcr_kpa']:.3f}",
                str(r["n"]),
                r["pattern"],
                relative(r),
                f"{r['dofs']:,}",
                f"{r['seconds']:.0f} s",
            ]
            for r in rows
        ),
    )


if __name__ == "__main__":
    main()
