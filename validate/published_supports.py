"""The shell FE of the three published 4 x 4 samples under the two limiting supports: side walls
clamped (the default) and the body free on a force-free 3-2-1 support (``--walls free``), default
mesh, follower load, with the auto mesh check. Writes ``validate/published_supports.yaml`` and
prints a Markdown table beside the measured pcr and the paper's FE.

    python3 validate/published_supports.py          # 6 runs, about 3 minutes
"""

from __future__ import annotations

import time

from _published import relative, row, samples, table, write

from sponge_fab.solve.analyse import analyse


def main() -> None:
    rows = []
    for sample, design in samples():
        for walls in ("clamped", "free"):
            t0 = time.perf_counter()
            res, _ = analyse(design, "default", walls=walls)
            conv = res.convergence
            assert conv is not None
            inner = [
                c.pcr_kpa for c in res.cells if 0 < c.row < design.rows - 1 and 0 < c.col < design.cols - 1
            ]
            tail = {
                "mode1_cells": len(res.modes[0].cells),
                "inner_cells_pcr_kpa": [round(min(inner), 4), round(max(inner), 4)] if inner else None,
                "mesh_change": round(conv.change, 5),
            }
            rows.append(row(sample, res, t0, {"walls": walls}, tail))
    write(rows, "published_supports.yaml")
    header = ["sample", "walls", "pcr (kPa)", "vs measured", "n", "first-group pattern", "cells in mode 1"]
    header += ["inner cells' pcr (kPa)", "mesh check", "DOFs", "time"]
    table(
        header,
        (
            [
                r["sample"],
                r["walls"],
                f"{r['pcr_kpa']:.3f}",
                relative(r),
                str(r["n"]),
                r["pattern"],
                str(r["mode1_cells"]),
                f"{r['inner_cells_pcr_kpa'][0]:.3f}-{r['inner_cells_pcr_kpa'][1]:.3f}",
                f"{100 * r['mesh_change']:+.2f} %",
                f"{r['dofs']:,}",
                f"{r['seconds']:.0f} s",
            ]
            for r in rows
        ),
    )


if __name__ == "__main__":
    main()
