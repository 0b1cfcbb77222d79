"""Benchmark: mold generation time and peak memory for 4x4 and 8x8 designs.

Each size runs in a fresh subprocess (so ru_maxrss is that size's peak). Columns: building the
mold set (manifold3d booleans), the checks (volumes, interference, clearance, enclosed volume,
then the withdrawal ray casting on its own), writing the mold parts (STL + 3MF with read-back
checks) and casting.md, total, peak resident memory, triangles of all mold parts. The designs are
checkerboards of h (1.2 / 2.0 mm) at pitch d = 22 mm, R = 7 mm, L = 25 mm, so the 8x8 still fits
the FDM profile's 220 x 220 mm bed.

    python validate/bench_molds.py [--sizes 4 8]
"""

from __future__ import annotations

import argparse

from _bench import run_child

_CHILD = r"""
import json, resource, sys, tempfile, time
from pathlib import Path
from sponge_fab.casting import build_molds, checks
from sponge_fab.casting.export import write_molds
from sponge_fab.design import design_from_dict
from sponge_fab.export import Manifest, atomic_output_dir
from sponge_fab.geometry.mesh import to_trimesh

n = int(sys.argv[1])
h = [[1.2 if (i + j) % 2 else 2.0 for j in range(n)] for i in range(n)]
design = design_from_dict({"name": f"bench{n}", "material": "elite-double-8", "rows": n,
    "cols": n, "d": 22, "R": 7, "L": 25, "t": 2.5, "a": 3, "h": h})
t0 = time.perf_counter()
molds = build_molds(design)
t1 = time.perf_counter()
found = [*checks.volumes(molds), *checks.interference(molds), *checks.clearance(molds),
         *checks.enclosed(design, molds)]
t2 = time.perf_counter()
found += checks.withdrawal(molds)
t3 = time.perf_counter()
manifest = Manifest.for_design(design)
with tempfile.TemporaryDirectory() as tmp, atomic_output_dir(Path(tmp) / "out") as out:
    write_molds(design, out, manifest, molds, found)
    manifest.write(out)
t4 = time.perf_counter()
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
tri = sum(len(to_trimesh(p.solid).faces) for p in molds.parts)
enc = {c.subject: c.value for c in found if c.name == "enclosed_volume"}
print(json.dumps({"n": n, "cells": n * n, "build_s": t1 - t0, "checks_s": t2 - t1,
    "withdrawal_s": t3 - t2, "write_s": t4 - t3, "total_s": t4 - t0, "peak_mib": peak_mib,
    "triangles": tri, "fails": sum(c.status == "fail" for c in found), "tray_enclosed": enc["tray"]}))
"""


def run(n: int) -> dict:
    return run_child(_CHILD, n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 8])
    args = parser.parse_args()
    rows = [run(n) for n in args.sizes]
    print(
        "| design | cells | triangles | build (s) | checks (s) | withdrawal rays (s) | write (s) | "
        "total (s) | peak RSS (MiB) | failed checks | tray enclosed vs body |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['n']}x{r['n']} | {r['cells']} | {r['triangles']} | {r['build_s']:.2f} | "
            f"{r['checks_s']:.2f} | {r['withdrawal_s']:.2f} | {r['write_s']:.2f} | {r['total_s']:.2f} | "
            f"{r['peak_mib']:.0f} | {r['fails']} | {100 * r['tray_enclosed']:+.3f} % |"
        )


if __name__ == "__main__":
    main()
