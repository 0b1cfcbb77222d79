"""Benchmark of the FE stage against a baseline: each case is the whole CLI command, run in a fresh
interpreter (wall time and peak memory are that run's own) once with the baseline checkout and
once with this code, in the same run, so the ratio holds on a shared machine. Not a test: prints a
table.

    git -C /work/main worktree add /tmp/fe-baseline 7d79742    # the baseline (main before issue 10)
    python3 validate/bench_fe.py [--baseline /tmp/fe-baseline] [--cases periodic,L36,...] [--dead-load]

Wall time counts on a quiet machine; on a shared one the CPU time (user + system, all threads) of
each run is printed too, as the steadier measure of the work done.

Cases: ``periodic`` (validate --periodic paper_L36, default fidelity, refinement included),
``L46`` / ``L36`` / ``L25`` (validate of the published 4 x 4 sample, default, refinement included),
``gripper-coarse`` / ``gripper`` (build templates/gripper4x2.yaml at coarse / default);
``solid-periodic`` (validate --model solid --periodic paper_L36, default, refinement included:
target <= 60 s) and ``solid-L36`` (the 4 x 4 solid at coarse, refined at default: target <= 5 min
and <= 8 GB). The solid cases need a baseline that has the solid model (7d79742 has none):

    git -C /work/main worktree add /tmp/solid-baseline 7401c5d   # before the solid used the windows
    python3 validate/bench_fe.py --baseline /tmp/solid-baseline --cases solid-periodic,solid-L36 \
        --new-only solid-L36                                     # the old 4 x 4 solid took > 10 min
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from _bench import ROOT, run_child

CASES = {
    "periodic": ("validate", "paper_L36.yaml", ["--periodic"]),
    "L46": ("validate", "paper_L46.yaml", []),
    "L36": ("validate", "paper_L36.yaml", []),
    "L25": ("validate", "paper_L25.yaml", []),
    "gripper-coarse": ("build", "gripper4x2.yaml", ["--fidelity", "coarse"]),
    "gripper": ("build", "gripper4x2.yaml", []),
    "solid-periodic": ("validate", "paper_L36.yaml", ["--model", "solid", "--periodic"]),
    "solid-L36": ("validate", "paper_L36.yaml", ["--model", "solid", "--fidelity", "coarse"]),
}

# Runs one CLI command in this interpreter (sys.path[0] is the checkout's root, so its sponge_fab
# is imported) and prints one JSON line: wall time, peak memory, exit code, FE figures.
CHILD = r"""
import contextlib, io, json, resource, runpy, sys, time
from pathlib import Path
out, command, *argv = sys.argv[1:]
args = [command, *argv, "-o", out] + (["--json"] if command == "validate" else [])
buf = io.StringIO()
t0 = time.perf_counter()
code = 0
with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
    sys.argv = ["sponge-fab", *args]
    try:
        runpy.run_module("sponge_fab", run_name="__main__")
    except SystemExit as exc:
        code = exc.code or 0
wall = time.perf_counter() - t0
usage = resource.getrusage(resource.RUSAGE_SELF)
peak, cpu = usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime
if command == "validate":
    fe = json.loads(buf.getvalue())
    cells = fe["cells"]
else:
    man = json.loads((Path(out) / "manifest.json").read_text())
    fe = man.get("fe", {})
    cells = [c.get("fe", {}) for c in man["cells"]]
conv = fe.get("convergence") or {}
print(json.dumps({"wall_s": wall, "cpu_s": cpu, "peak_mb": peak, "exit": code, "pcr_kpa": fe.get("pcr_kpa"),
                  "dofs": fe.get("dofs"), "check_kpa": conv.get("refined_pcr_kpa")
                  or [m["pcr_kpa"] for m in conv.get("levels", []) if m["dofs"] != fe.get("dofs")],
                  "cells": len(cells), "covered": sum(c.get("pcr_kpa") is not None for c in cells)}))
"""


def run_case(name: str, root: Path) -> dict:
    command, template, extra = CASES[name]
    with tempfile.TemporaryDirectory() as tmp:
        return run_child(
            CHILD, Path(tmp) / "out", command, str(ROOT / "templates" / template), *extra, root=root
        )


def _checks(kpa) -> str:
    return ", ".join(f"{p:.4f}" for p in kpa) if isinstance(kpa, list) else f"{kpa}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="/tmp/fe-baseline", help="checkout of the baseline version")
    ap.add_argument(
        "--cases",
        default="periodic,L36,gripper-coarse,gripper",
        help=f"comma-separated, of {', '.join(CASES)}",
    )
    ap.add_argument("--dead-load", action="store_true", help="also: follower vs dead load, new code")
    ap.add_argument("--new-only", default="", help="comma-separated cases run with this code only")
    args = ap.parse_args()
    base = Path(args.baseline)
    rows = []
    for name in args.cases.split(","):
        new_only = name in args.new_only.split(",")
        b = run_case(name, base) if (base / "sponge_fab").is_dir() and not new_only else None
        n = run_case(name, ROOT)
        rows.append((name, b, n))
        print(name, "baseline", b, "\n", name, "new", n, flush=True)
    print(
        "\n| case | baseline wall (s) | new wall (s) | speed-up | baseline CPU (s) | new CPU (s) "
        "| CPU ratio | baseline peak (MB) | new peak (MB) | baseline pcr (kPa) | new pcr (kPa) | drift "
        "| cells with FE pcr (baseline / new) | dofs | mesh check: other meshes' mode 1, new (kPa) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, b, n in rows:
        if b is None:
            b = {
                "wall_s": float("nan"),
                "cpu_s": float("nan"),
                "peak_mb": float("nan"),
                "pcr_kpa": None,
                "covered": "-",
            }
        drift = f"{100 * (n['pcr_kpa'] / b['pcr_kpa'] - 1):+.2f} %" if b["pcr_kpa"] and n["pcr_kpa"] else "-"
        bp = f"{b['pcr_kpa']:.4f}" if b["pcr_kpa"] else "-"
        print(
            f"| {name} | {b['wall_s']:.1f} | {n['wall_s']:.1f} | {b['wall_s'] / n['wall_s']:.1f}x "
            f"| {b['cpu_s']:.1f} | {n['cpu_s']:.1f} | {b['cpu_s'] / n['cpu_s']:.1f}x | {b['peak_mb']:.0f} "
            f"| {n['peak_mb']:.0f} | {bp} | {n['pcr_kpa']:.4f} | {drift} "
            f"| {b['covered']} / {n['covered']} of {n['cells']} | {n['dofs']} "
            f"| {_checks(n['check_kpa'])} |"
        )
    if args.dead_load:
        for name in ("L46", "L36", "L25"):
            _, template, _ = CASES[name]
            loads = {}
            for load in ("follower", "dead"):
                r = run_child(DEAD, str(ROOT / "templates" / template), load)
                loads[load] = r["pcr_kpa"]
            change = 100 * (loads["dead"] / loads["follower"] - 1)
            print(
                f"{name}: follower {loads['follower']:.4f} kPa, dead load {loads['dead']:.4f} kPa: the "
                f"load-stiffness term changes pcr by {change:+.1f} %"
            )


DEAD = r"""
import json, sys
from sponge_fab.design import load_design
from sponge_fab.solve import analyse
res, _ = analyse(load_design(sys.argv[1]), load=sys.argv[2], mesh_check="off")
print(json.dumps({"pcr_kpa": res.pcr_kpa}))
"""


if __name__ == "__main__":
    main()
