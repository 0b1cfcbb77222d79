"""Shell vs solid over h/R: periodic 2 x 2 cells of paper_L36 with the wall thickness varied, both
models at coarse fidelity, follower load. Writes sponge_fab/data/model_uncertainty.yaml (read by
sponge_fab.solve.uncertainty) and docs/figures/model_uncertainty.png.

    python3 validate/sweep_model.py            # 5 solid runs of one to a few minutes each
"""

from __future__ import annotations

import time
from pathlib import Path

import yaml

from sponge_fab.design import load_design
from sponge_fab.solve.analyse import analyse

ROOT = Path(__file__).resolve().parents[1]
H_MM = (0.5, 1.0, 1.5, 2.0, 2.5)  # h/R = 0.05 .. 0.25 at R = 10


def main() -> None:
    base = load_design(ROOT / "templates" / "paper_L36.yaml")
    points = []
    for h in H_MM:
        design = base.model_copy(update={"h": tuple((h,) * base.cols for _ in range(base.rows))})
        row = {"h_over_R": h / base.R}
        for model in ("shell", "solid"):
            t0 = time.perf_counter()
            res, _ = analyse(
                design,
                fidelity="coarse",
                periodic=True,
                model=model,
                load="follower",
                mesh_check="off",
            )
            row.update(
                {
                    f"{model}_kpa": round(res.pcr_kpa, 5),
                    f"{model}_n": res.modes[0].n,
                    f"{model}_dofs": res.dofs,
                    f"{model}_s": round(time.perf_counter() - t0, 1),
                }
            )
        print(row, flush=True)
        points.append(row)
    data = {
        "design": "paper_L36 periodic 2x2 cell",
        "L": base.L,
        "R": base.R,
        "load": "follower",
        "fidelity": "coarse",
        "points": points,
    }
    (ROOT / "sponge_fab" / "data" / "model_uncertainty.yaml").write_text(
        yaml.safe_dump(data, sort_keys=False)
    )
    from sponge_fab.solve.uncertainty import plot_sweep, sweep

    sweep.cache_clear()
    (ROOT / "docs" / "figures").mkdir(exist_ok=True)
    plot_sweep(ROOT / "docs" / "figures" / "model_uncertainty.png")


if __name__ == "__main__":
    main()
