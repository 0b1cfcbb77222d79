"""Benchmark of the nonlinear inflation (issue 11): the periodic 2 x 2 cells of the published
samples (or with ``--walled`` the whole 4 x 4 samples, side walls fixed, as measured), each the
whole ``sponge-fab inflate [--periodic]`` command in a fresh interpreter (wall time, CPU time and
peak memory are that run's own), to the pressure maximum (``--stop-at-pcr``)
or with ``--full`` along the whole default path (twice the linear volume change at the analytical
pcr), where the pattern is read at 1.2 x the volume change at pcr. With ``--baseline DIR`` (a
checkout of another version, e.g. ``git worktree add /tmp/nl-before <commit>``) each case runs
with that version first, then with this one, in the same run. Not a test: prints a table beside
the published values.

    python3 validate/bench_inflate.py [--cases L46,L36,L25] [--fidelity coarse] [--imperfection F]
        [--full] [--walled] [--baseline DIR] [--add-length MM] [--seed-window FRACTION]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml
from _bench import ROOT, run_child
from _published import samples

from sponge_fab.choices import IMPERFECTION_H
from sponge_fab.design import load_design

# the published samples (validate/published.yaml: measured and FE pcr, pattern), by id
PUBLISHED = {sample["id"]: sample for sample, _ in samples()}

CHILD = r"""
import contextlib, io, json, resource, runpy, sys, time
out, design, fidelity, imperfection, full, walled, extra = sys.argv[1:]
args = ["inflate", design, "-o", out, "--json", "--fidelity", fidelity, "--imperfection", imperfection]
args += extra.split()
args += ([] if walled == "1" else ["--periodic"]) + ([] if full == "1" else ["--stop-at-pcr"])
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
text = buf.getvalue()
res = json.loads(text[text.index("{"):]) if "{" in text else {}
import csv, pathlib
pv = pathlib.Path(out) / "pv.csv"
rows = list(csv.DictReader(pv.open())) if pv.exists() else []
newton = [sum(int(r[k]) for r in rows) for k in ("newton_iterations", "factorisations")]
print(json.dumps({"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "peak_mb": usage.ru_maxrss / 1024,
                  "exit": code, "pcr_kpa": res.get("pcr_kpa"), "rule": res.get("pcr_rule"),
                  "pattern": res.get("pattern"), "dofs": res.get("dofs"), "steps": len(res.get("steps", [])),
                  "mode1_kpa": res.get("imperfection", {}).get("mode1_pcr_kpa"),
                  "seed": [(m["mode"], m["n"])
                           for m in res.get("imperfection", {}).get("seed", {}).get("modes", [])],
                  "cells_n": [c.get("n") for c in res.get("cells", [])],
                  "pattern_at": res.get("pattern_at"),
                  "end_ml": (res.get("steps") or [{}])[-1].get("dv_ml"), "newton": newton}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="L46,L36,L25", help="comma-separated, of L46, L36, L25")
    ap.add_argument("--fidelity", default="coarse")
    ap.add_argument("--imperfection", default=str(IMPERFECTION_H), help="fraction of h")
    ap.add_argument("--full", action="store_true", help="the whole default path, not just to pcr")
    ap.add_argument(
        "--walled", action="store_true", help="the 4 x 4 sample, side walls fixed (not the periodic cell)"
    )
    ap.add_argument("--baseline", type=Path, help="a checkout of the version to compare with")
    ap.add_argument(
        "--seed-window",
        metavar="FRACTION",
        help="inflate --seed-window (default: the tool's; 0: mode 1 alone); not passed when not given",
    )
    ap.add_argument(
        "--add-length",
        type=float,
        default=0.0,
        metavar="MM",
        help="lengthen the cylinders by MM (e.g. t: the paper's shell FE runs them between the plates' "
        "mid-planes)",
    )
    args = ap.parse_args()
    versions = [("baseline", args.baseline), ("this", ROOT)] if args.baseline else [("this", ROOT)]
    model = "4 x 4 sample, side walls fixed" if args.walled else "periodic 2 x 2 cell"
    path = "whole default path" if args.full else "to the pressure maximum (--stop-at-pcr)"
    longer = f", cylinders {args.add_length:g} mm longer than the templates'" if args.add_length else ""
    extra = "" if args.seed_window is None else f"--seed-window {args.seed_window}"
    window = "" if args.seed_window is None else f", seed window {args.seed_window}"
    print(f"{model}, {args.fidelity}, imperfection {args.imperfection} h{window}, {path}{longer}\n")
    print(
        "| sample | version | pcr from the path (kPa) | rule | linear solid mode 1 (kPa) | seed modes (n) "
        "| measured "
        "| paper FE | vs measured | pattern (cells' n) at dV (ml), p (kPa) | published pattern "
        "| end dV (ml) | steps | iterations / factorisations | dofs | wall (s) | CPU (s) | peak (MB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, (version, root) in ((n, v) for n in args.cases.split(",") for v in versions):
        with tempfile.TemporaryDirectory() as tmp:
            design = ROOT / "templates" / f"paper_{name}.yaml"
            if args.add_length:
                design = _lengthened(design, args.add_length, Path(tmp))
            out = Path(tmp) / "out"
            r = run_child(
                CHILD,
                out,
                design,
                args.fidelity,
                args.imperfection,
                int(args.full),
                int(args.walled),
                extra,
                root=root,
            )
        published = PUBLISHED[name]
        meas, fe = published["pcr_experiment"], published["pcr_fe"]
        pcr = r["pcr_kpa"]
        rel = f"{100 * (pcr / meas - 1):+.1f} %" if pcr else "-"
        shown = f"{pcr:.4f}" if pcr else "none"
        mode1 = f"{r['mode1_kpa']:.4f}" if r["mode1_kpa"] else "-"
        seed = ", ".join(f"{m} ({n})" for m, n in r["seed"]) or "1"
        at = r["pattern_at"]
        ns = ", ".join(str(n) for n in r["cells_n"])
        pattern = f"{r['pattern']} ({ns}) at {at['dv_ml']:.2f}, {at['p_kpa']:.4f}" if at else "-"
        end = f"{r['end_ml']:.2f}" if r["end_ml"] is not None else "-"
        print(
            f"| {name} | {version} | {shown} | {r['rule']} | {mode1} | {seed} | {meas} | {fe} | {rel} "
            f"| {pattern} | {published['pattern']} | {end} | {r['steps']} "
            f"| {r['newton'][0]} / {r['newton'][1]} "
            f"| {r['dofs']} | {r['wall_s']:.0f} | {r['cpu_s']:.0f} | {r['peak_mb']:.0f} |",
            flush=True,
        )


def _lengthened(template: Path, added_mm: float, folder: Path) -> Path:
    """A copy of ``template`` in ``folder`` with its cylinders ``added_mm`` longer (validated)."""
    design = load_design(template)
    longer = design.replace(L=design.L + added_mm)
    path = folder / template.name
    path.write_text(yaml.safe_dump(longer.model_dump(mode="json"), sort_keys=False))
    return path


if __name__ == "__main__":
    main()
