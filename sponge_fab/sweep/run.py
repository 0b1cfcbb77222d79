"""``run_sweep``: sample the SPEC, send batches of points to Dask, record rows as they arrive,
consolidate, plot."""

from __future__ import annotations

import math
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from sponge_fab.sweep import store
from sponge_fab.sweep.cluster import ClusterInfo, dask_client, require_dask
from sponge_fab.sweep.evaluate import evaluate_batch, evaluate_point
from sponge_fab.sweep.plots import plot_design_space, plot_parameters
from sponge_fab.sweep.sampling import Point, make_points
from sponge_fab.sweep.spec import SweepSpec

# Analytical points are cheap (milliseconds): send them in batches so that the scheduler's
# per-task overhead (about a millisecond) does not dominate; a few batches per worker keep the
# load balanced. FE and mold checks take seconds per point: one point per task.
MAX_BATCH = 500
BATCHES_PER_WORKER = 4


@dataclass(frozen=True)
class Progress:
    """Counts of points: finished in this run (``done``), of which ``failed`` (invalid or a stage
    failed), ``skipped`` (already finished in ``OUT``, with ``--resume``) and ``total``."""

    done: int
    failed: int
    skipped: int
    total: int

    @property
    def remaining(self) -> int:
        return self.total - self.skipped - self.done


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did: counts, files, cluster, wall time, peak memory per worker (bytes)."""

    progress: Progress
    computed: tuple[str, ...]  # keys of the points computed in this run
    results: tuple[Path, ...]
    plots: tuple[Path, ...]
    cluster: ClusterInfo | None
    seconds: float
    worker_peak_rss: dict[str, int] = field(default_factory=dict)
    worker_cpu_s: dict[str, float] = field(default_factory=dict)  # CPU time each worker spent on the sweep


def batch_size(n_points: int, workers: int, stages: tuple[str, ...]) -> int:
    """Points per Dask task: 1 for FE and mold checks, else a few batches per worker (<= MAX_BATCH)."""
    if "fe" in stages or "nonlinear" in stages or "molds-check" in stages:
        return 1
    return max(1, min(MAX_BATCH, math.ceil(n_points / (workers * BATCHES_PER_WORKER))))


def run_sweep(
    spec: SweepSpec,
    out: Path,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    on_progress: Callable[[Progress], None] | None = None,
    on_cluster: Callable[[ClusterInfo], None] | None = None,
    plots: bool = True,
) -> SweepResult:
    """Run the sweep of ``spec`` into ``out`` (see ``docs/sweep.md``).

    Bad input (the SPEC's points, the folder, a missing Dask) raises :class:`DesignError` before
    any work. A failing point is recorded with its reason and never stops the sweep.
    """
    t0 = time.perf_counter()
    require_dask()
    base, points = make_points(spec)
    store.check_out(out, resume)
    record = {"tool": "sponge-fab sweep", "spec": spec.model_dump(mode="json"), "points": len(points)}
    done = store.start(out, resume, record)
    todo = [p for p in points if p.key not in done]
    count = {"done": 0, "failed": 0}
    skipped = len(points) - len(todo)
    notify = on_progress or (lambda _p: None)

    def finish(rows: list[dict], write: bool = True) -> None:
        if write:
            store.write_rows(out, rows, list(spec.vary))
        by_key: dict[str, list[dict]] = {}
        for r in rows:
            by_key.setdefault(r["point_key"], []).append(r)
        done.update(by_key)
        count["done"] += len(by_key)
        count["failed"] += sum(rs[0]["status"] != "ok" for rs in by_key.values())
        notify(Progress(count["done"], count["failed"], skipped, len(points)))

    notify(Progress(0, 0, skipped, len(points)))
    invalid = [p for p in todo if p.error is not None]  # refused while checking the SPEC
    valid = [p for p in todo if p.error is None]
    if invalid:
        finish([r for p in invalid for r in evaluate_point(p, spec.stages, spec.options)])
    info, peaks, cpu = None, {}, {}
    if valid:
        with dask_client(scheduler, workers) as (client, info):
            if on_cluster:
                on_cluster(info)
            cpu0 = client.run(time.process_time)
            _run_on(client, valid, spec, info.workers, finish)
            cpu = {w: t - cpu0.get(w, 0.0) for w, t in client.run(time.process_time).items()}
            peaks = client.run(_peak_rss)
    ordered = [dict(r, point=p.index) for p in points for r in done.get(p.key, [])]
    files = store.write_results(out, ordered, list(spec.vary))
    pictures: list[Path] = []
    if plots:
        pictures = [
            *plot_parameters(ordered, list(spec.vary), out / store.PLOTS),
            plot_design_space(ordered, base, out / store.PLOTS),
        ]
    prog = Progress(count["done"], count["failed"], skipped, len(points))
    seconds = time.perf_counter() - t0
    store.write_json(
        out / store.MARKER,
        {
            **record,
            "done": prog.done,
            "failed": prog.failed,
            "skipped": prog.skipped,
            "seconds": round(seconds, 3),
            "worker_peak_rss_bytes": peaks,
            "worker_cpu_s": cpu,
            "files": store.own_outputs(out),
        },
    )
    return SweepResult(prog, tuple(p.key for p in todo), files, tuple(pictures), info, seconds, peaks, cpu)


def _run_on(client, valid: list[Point], spec: SweepSpec, workers: int, finish) -> None:
    from distributed import as_completed

    size = batch_size(len(valid), workers, spec.stages)
    batches = [valid[i : i + size] for i in range(0, len(valid), size)]
    futures = {client.submit(evaluate_batch, b, spec.stages, spec.options, pure=False): b for b in batches}
    for fut in as_completed(futures):
        batch = futures[fut]
        try:
            rows = fut.result()
        except Exception as exc:  # the worker died or the task could not run: record, do not store
            reason = f"worker: {type(exc).__name__}: {exc}".splitlines()[0]
            rows = [
                dict(r, status="failed", reason=reason)
                for p in batch
                for r in evaluate_point(_as_invalid(p), ())
            ]
            finish(rows, write=False)  # not in OUT/points/, so --resume runs these points again
        else:
            finish(rows)
        fut.release()


def _as_invalid(p: Point) -> Point:
    return Point(p.index, p.values, p.raw, p.key, None, "not run")  # rows with the inputs only


def _peak_rss() -> int:
    """Peak resident memory (bytes) of this process so far (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
