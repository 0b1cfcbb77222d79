"""Benchmark: full ``build`` of templates/gripper4x2.yaml and of a published 4x4 sample, wall time
per stage and peak memory (each build in a fresh subprocess, so ru_maxrss is that build's peak).

    python validate/bench_build.py [--fidelity default] [--templates gripper4x2 paper_L36]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from _bench import ROOT, run_child

_CHILD = r"""
import json, resource, sys, time
from pathlib import Path
from sponge_fab.build import BuildOptions, build
t0 = time.perf_counter()
res = build(Path(sys.argv[1]), Path(sys.argv[2]), BuildOptions(fe=True, fidelity=sys.argv[3]))
m = res.manifest
print(json.dumps({"timings": m["build"]["timings_s"], "total": time.perf_counter() - t0,
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "dofs": m.get("fe", {}).get("dofs"), "pcr": m.get("fe", {}).get("pcr_kpa")}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fidelity", default="default")
    ap.add_argument("--templates", nargs="+", default=["gripper4x2", "paper_L36"])
    args = ap.parse_args()
    stages = ("body", "molds", "analytical", "fe", "export", "report")
    print(f"| design | {' | '.join(stages)} | total (s) | peak memory (MiB) | FE DOFs | FE pcr (kPa) |")
    print("|---|" + "---:|" * (len(stages) + 4))
    for name in args.templates:
        with tempfile.TemporaryDirectory() as tmp:
            r = run_child(_CHILD, ROOT / "templates" / f"{name}.yaml", Path(tmp) / "out", args.fidelity)
        cols = " | ".join(f"{r['timings'].get(s, 0.0):.1f}" for s in stages)
        print(
            f"| {name} ({args.fidelity}) | {cols} | {r['total']:.1f} | {r['rss_mb']:.0f} | "
            f"{r['dofs']} | {r['pcr']:.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
