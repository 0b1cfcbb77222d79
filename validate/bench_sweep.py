"""Benchmark of ``sponge-fab sweep`` on Dask. Not a test: prints what it measured.

1. a 10,000-point analytical sweep (Latin hypercube over L, both rows' h and E of the gripper) on
   the default LocalCluster (one worker per core), wall time from SPEC to results.parquet;
2. a 16-point coarse-FE sweep (fluidic2x1, L varied) on 1 worker and on 2 workers, in the same run,
   repeated (``--repeats``, default 3, the two counts interleaved), and the speed-up of the
   medians, of the whole sweep and of its work once the cluster is up (the LocalCluster's start-up
   is the same for 1 and 2 workers, so it only dilutes the ratio);
3. the peak resident memory of each worker, and the machine's load average before and after
   (the machine may be shared: ratios within one run are what count).

    python3 validate/bench_sweep.py [--skip-fe] [--points 10000] [--fe-points 16] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import yaml

from sponge_fab.sweep import load_spec, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def _spec(folder: Path, body: dict) -> Path:
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(body))
    return path


def _run(body: dict, workers: int | None) -> tuple[float, float, object]:
    """Wall time of the whole sweep and of its work alone (from the moment the cluster is up to the
    end: the cluster's start-up, the same for any worker count, left out), and the result."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_spec(_spec(Path(tmp), body))
        up: list[float] = []
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_sweep(
            spec,
            Path(tmp) / "out",
            workers=workers,
            plots=False,
            on_cluster=lambda _i: up.append(time.perf_counter()),
        )
        end = time.perf_counter()
        wall, work = end - t0, end - (up[0] if up else t0)
        print(
            f"  (cluster start {wall - work:.1f} s; client CPU {time.process_time() - c0:.1f} s, load "
            f"average {os.getloadavg()})",
            flush=True,
        )
        return wall, work, res


def _mib(res) -> str:
    cpu = ", ".join(f"{v:.1f}" for v in res.worker_cpu_s.values())
    return ", ".join(f"{v / 2**20:.0f}" for v in res.worker_peak_rss.values()) + f" MiB; worker CPU {cpu} s"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--fe-points", type=int, default=16)
    ap.add_argument("--skip-fe", action="store_true")
    ap.add_argument("--repeats", type=int, default=3, help="FE sweep pairs (1 and 2 workers), interleaved")
    args = ap.parse_args()
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()}", flush=True)
    analytical = {
        "base": str(ROOT / "templates" / "gripper4x2.yaml"),
        "vary": {
            "L": {"min": 25, "max": 46},
            "h.rows[0]": {"min": 1.0, "max": 2.0},
            "E": {"min": 200, "max": 260},
        },
        "sampling": {"method": "lhs", "n": args.points, "seed": 1},
        "stages": ["analytical"],
    }
    wall, _, res = _run(analytical, None)
    p = res.progress
    print(
        f"analytical sweep: {p.done} points ({p.failed} failed) x 8 cells on {res.cluster.workers} "
        f"workers: {wall:.1f} s wall (cluster start included), {p.done / wall:.0f} points/s; "
        f"peak memory per worker {_mib(res)}",
        flush=True,
    )
    if args.skip_fe:
        return
    lengths = [40.0 + 8.0 * k / (args.fe_points - 1) for k in range(args.fe_points)]
    fe = {
        "base": str(ROOT / "templates" / "fluidic2x1.yaml"),
        "vary": {"L": lengths},
        "stages": ["analytical", {"fe": {"fidelity": "coarse"}}],
    }
    times: dict[int, list[float]] = {1: [], 2: []}
    works: dict[int, list[float]] = {1: [], 2: []}
    for rep in range(args.repeats):  # interleaved, so a slow spell of the machine hits both counts
        for workers in (1, 2):
            wall, work, res = _run(fe, workers)
            times[workers].append(wall)
            works[workers].append(work)
            print(
                f"[{rep + 1}/{args.repeats}] FE sweep ({args.fe_points} points, coarse) on {workers} "
                f"worker(s): {wall:.1f} s wall ({work:.1f} s after the cluster is up), "
                f"{res.progress.failed} failed; peak memory per worker {_mib(res)}; load average now "
                f"{os.getloadavg()}",
                flush=True,
            )
    pairs = ", ".join(f"{a / b:.2f}x" for a, b in zip(times[1], times[2], strict=True))
    print(
        f"FE speed-up 2 workers vs 1 (medians of {args.repeats}): "
        f"{statistics.median(times[1]) / statistics.median(times[2]):.2f}x whole sweep, "
        f"{statistics.median(works[1]) / statistics.median(works[2]):.2f}x once the cluster is up "
        f"(target >= 1.7x); each repeat, whole sweep: {pairs}",
        flush=True,
    )


if __name__ == "__main__":
    main()
