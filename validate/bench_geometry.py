"""Benchmark: body build + export time and peak memory for 2x2, 4x4, 8x8 and 16x16 designs.

Each size runs in a fresh subprocess (so ru_maxrss is that size's peak). Columns: mesh build
(manifold3d), exact solid build (CadQuery/OCC), writing + read-back checks of STL/STEP/3MF and
the manifest, total, peak resident memory, triangles, and the STL volume error. The growth rate
is the slope of log(time) against log(cells) between the smallest and largest size.

    python validate/bench_geometry.py [--sizes 2 4 8 16]
"""

from __future__ import annotations

import argparse
import math

from _bench import run_child

_CHILD = r"""
import json, resource, sys, tempfile, time
from pathlib import Path
from sponge_fab.design import design_from_dict
from sponge_fab.export import Manifest, Part, atomic_output_dir, write_part
from sponge_fab.geometry import body_mesh, body_solid, body_volume_mm3, face_names

n = int(sys.argv[1])
h = [[1.5 if (i + j) % 2 else 2.5 for j in range(n)] for i in range(n)]  # a checkerboard
design = design_from_dict({"name": f"bench{n}", "material": "elite-double-8", "rows": n,
    "cols": n, "d": 30, "R": 10, "L": 36, "t": 3, "a": 3, "h": h})
t0 = time.perf_counter()
mesh = body_mesh(design)
t1 = time.perf_counter()
solid = body_solid(design)
names = face_names(design, solid)
t2 = time.perf_counter()
part = Part(f"{design.name}_body", "body", mesh, body_volume_mm3(design), solid, names)
manifest = Manifest.for_design(design)
with tempfile.TemporaryDirectory() as tmp, atomic_output_dir(Path(tmp) / "out") as out:
    record = write_part(part, out, manifest.metadata)
    manifest.add_part(record)
    manifest.write(out)
t3 = time.perf_counter()
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"n": n, "cells": n * n, "mesh_s": t1 - t0, "solid_s": t2 - t1,
    "export_s": t3 - t2, "total_s": t3 - t0, "peak_mib": peak_mib, "triangles": len(mesh.faces),
    "stl_rel_err": record.volume_mm3["stl"] / record.volume_mm3["closed_form"] - 1}))
"""


def run(n: int) -> dict:
    return run_child(_CHILD, n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8, 16])
    args = parser.parse_args()
    rows = [run(n) for n in args.sizes]
    print(
        "| design | cells | triangles | mesh (s) | solid (s) | export+checks (s) | total (s) | "
        "peak RSS (MiB) | STL volume error |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['n']}x{r['n']} | {r['cells']} | {r['triangles']} | {r['mesh_s']:.3f} | "
            f"{r['solid_s']:.3f} | {r['export_s']:.3f} | {r['total_s']:.3f} | "
            f"{r['peak_mib']:.0f} | {100 * r['stl_rel_err']:+.4f} % |"
        )
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        for key in ("mesh_s", "solid_s", "export_s", "total_s"):
            slope = math.log(b[key] / a[key]) / math.log(b["cells"] / a["cells"])
            print(f"growth of {key[:-2]} time from {a['cells']} to {b['cells']} cells: ~ cells^{slope:.2f}")
        # the slope between the two largest sizes, where fixed costs no longer dominate
        a = rows[-2]
        slope = math.log(b["total_s"] / a["total_s"]) / math.log(b["cells"] / a["cells"])
        print(f"growth of total time from {a['cells']} to {b['cells']} cells: ~ cells^{slope:.2f}")


if __name__ == "__main__":
    main()
