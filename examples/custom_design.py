"""Build a custom design in code (a 3x3 checkerboard of two wall thicknesses) and predict it.

Run: python examples/custom_design.py
"""

from __future__ import annotations

import sponge_fab
from sponge_fab.analytical import actuation_groups
from sponge_fab.design import design_from_dict


def checkerboard(rows: int = 3, cols: int = 3, thin: float = 1.2, thick: float = 2.0):
    """A design whose cells alternate between two wall thicknesses (mm)."""
    h = [[thin if (i + j) % 2 == 0 else thick for j in range(cols)] for i in range(rows)]
    return design_from_dict(
        {
            "name": "checkerboard3x3",
            "material": "elite-double-8",
            "rows": rows,
            "cols": cols,
            "d": 30,
            "R": 10,
            "L": 40,
            "t": 3,
            "a": 3,
            "h": h,
        }
    )


def main() -> None:
    design = checkerboard()
    groups = actuation_groups(sponge_fab.predict(design))
    for k, g in enumerate(groups, 1):
        print(f"group {k}: {len(g.cells)} cells buckle at {g.pcr_min_kpa:.3f} kPa (n = {g.n})")


if __name__ == "__main__":
    main()
