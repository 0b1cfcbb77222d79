"""Benchmark: `predict` on a 20x20 design and `map` at 500 points per curve (wall times)."""

from __future__ import annotations

import time

import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.analytical.designspace import design_space
from sponge_fab.analytical.shell import critical_pressure
from sponge_fab.design import design_from_dict


def main() -> None:
    rng = np.random.default_rng(0)
    h = np.round(rng.uniform(1.0, 2.5, size=(20, 20)), 3).tolist()
    design = design_from_dict(
        {
            "name": "bench20",
            "material": "elite-double-8",
            "rows": 20,
            "cols": 20,
            "d": 30,
            "R": 10,
            "L": 36,
            "t": 3,
            "a": 3,
            "h": h,
        }
    )
    critical_pressure.cache_clear()
    t0 = time.perf_counter()
    cells = predict(design)
    t1 = time.perf_counter()
    print(
        f"predict 20x20 ({len(cells)} cells, {len({c.h_mm for c in cells})} distinct h, cold): "
        f"{1e3 * (t1 - t0):.1f} ms"
    )
    critical_pressure.cache_clear()
    t0 = time.perf_counter()
    curves = design_space(points=500)
    t1 = time.perf_counter()
    print(f"map, {len(curves)} curves x 500 points: {1e3 * (t1 - t0):.1f} ms")


if __name__ == "__main__":
    main()
