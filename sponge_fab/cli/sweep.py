"""``sponge-fab sweep`` and ``sponge-fab tolerance``: many designs, and fabrication error, on Dask."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from sponge_fab.cli.app import DesignFile, app, console, example, user_errors
from sponge_fab.errors import DesignError

SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Address of an existing Dask scheduler (tcp://HOST:PORT); default: a "
        "LocalCluster on this machine.",
    ),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option("--workers", min=1, max=512, help="LocalCluster worker processes (default: one per core)."),
]


def _check_cluster_options(scheduler: str | None, workers: int | None) -> None:
    if scheduler and workers:
        raise DesignError(
            "--workers applies to the LocalCluster only; an existing cluster (--scheduler) "
            "has its own workers"
        )
    if scheduler and not scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")):
        raise DesignError(f"--scheduler = {scheduler!r}: give an address such as tcp://HOST:8786")


def _cluster_line(info) -> None:
    mem = (
        f", memory limit {info.memory_limit_bytes / 2**30:.1f} GiB per worker"
        if info.memory_limit_bytes
        else ""
    )
    where = "LocalCluster" if info.local else "cluster"
    dash = info.dashboard or "not available (pip install bokeh)"
    console.print(
        f"{where} {info.scheduler}: {info.workers} workers{mem}; dashboard: {dash}",
        highlight=False,
        soft_wrap=True,
    )
    sys.stdout.flush()


class _Reporter:
    """A rich progress bar on a terminal; plain flushed lines (about one a second) otherwise."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.task: Any = None
        self.last = 0.0

    def __enter__(self) -> _Reporter:
        if console.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(
                TextColumn("sweep"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.description}"),
                TimeElapsedColumn(),
                console=console,
            )
            self.bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def __call__(self, p) -> None:
        text = f"done {p.done}, failed {p.failed}, remaining {p.remaining}" + (
            f", skipped {p.skipped} (finished earlier)" if p.skipped else ""
        )
        if self.bar is not None:
            if self.task is None:
                self.task = self.bar.add_task(text, total=p.total - p.skipped)
            self.bar.update(self.task, completed=p.done, description=text)
            return
        now = time.monotonic()
        if now - self.last >= 1.0 or p.remaining == 0:
            self.last = now
            print(f"sweep: {text} of {p.total}", flush=True)


@app.command(
    "sweep",
    epilog="SPEC.yaml: a base design, what varies, the sampling and the stages (docs/sweep.md); "
    "examples/ has three.\n\n"
    + example("sponge-fab sweep examples/sweep_L_and_h.yaml -o build/sweep", design=False),
)
@user_errors
def sweep_cmd(
    spec_file: Annotated[Path, typer.Argument(help="Sweep SPEC (YAML), see docs/sweep.md.")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Output folder: new, empty, or an earlier sweep output.")
    ],
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Skip the points already finished in OUT.")
    ] = False,
) -> None:
    """Run the design points of a SPEC (analytical, FE, mold checks) on Dask; results.parquet/.csv."""
    from sponge_fab.sweep import load_spec, run_sweep
    from sponge_fab.sweep.cluster import require_dask

    _check_cluster_options(scheduler, workers)
    require_dask()
    spec = load_spec(spec_file)
    with _Reporter() as report:
        result = run_sweep(
            spec, output, scheduler, workers, resume, on_progress=report, on_cluster=_cluster_line
        )
    p = result.progress
    console.print(
        f"{p.done} points computed ({p.failed} failed), {p.skipped} finished earlier, {result.seconds:.1f} s",
        highlight=False,
        soft_wrap=True,
    )
    if result.worker_peak_rss:
        peak = max(result.worker_peak_rss.values()) / 2**20
        console.print(f"peak memory per worker: {peak:.0f} MiB", highlight=False, soft_wrap=True)
    if p.failed:
        console.print(
            f"[yellow]warning:[/] {p.failed} points failed or were refused; see the "
            "status and reason columns",
            highlight=False,
            soft_wrap=True,
        )
    console.print(
        "wrote " + ", ".join(str(f) for f in (*result.results, *result.plots)),
        highlight=False,
        soft_wrap=True,
    )


@app.command("tolerance")
@user_errors
def tolerance_cmd(
    design_file: DesignFile,
    samples: Annotated[
        int, typer.Option("--samples", min=10, max=1_000_000, help="Monte Carlo samples.")
    ] = 2000,
    process: Annotated[
        str | None,
        typer.Option("--process", help="Process profile whose tolerances apply (default: the design's)."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON for scripts.")] = False,
    fe: Annotated[
        bool, typer.Option("--fe", help="FE (coarse) samples through Dask instead of the analytical model.")
    ] = False,
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
) -> None:
    """Monte Carlo of fabrication error: each cell's pcr spread and each window's chance to stay open."""
    from sponge_fab.design import load_design
    from sponge_fab.sweep.tolerance import tolerance_summary

    _check_cluster_options(scheduler, workers)
    if not 0 <= seed < 2**32:
        raise DesignError(f"--seed {seed}: must be a whole number from 0 to {2**32 - 1}")
    design = load_design(design_file)
    result = tolerance_summary(
        design, samples, seed, process=process, fe=fe, scheduler=scheduler, workers=workers
    )
    if as_json:
        print(json.dumps(result.as_dict(), indent=2))
        return
    table = Table(
        title=f"{design.name}: pcr under fabrication error ({result.samples} samples, {result.model})"
    )
    for col in ("row", "col", "nominal (kPa)", "p05", "p50", "p95"):
        table.add_column(col, justify="right")
    for c in result.cells:
        table.add_row(
            str(c.row),
            str(c.col),
            f"{c.nominal_kpa:.3f}",
            f"{c.p05_kpa:.3f}",
            f"{c.p50_kpa:.3f}",
            f"{c.p95_kpa:.3f}",
        )
    console.print(table)
    for w in result.windows:
        console.print(
            f"window {w.lower_group + 1}-{w.upper_group + 1}: P(open) = {w.p_open:.3f} at the "
            f"set-point {w.setpoint_kpa:.3f} kPa (open-probability >= 0.9 from "
            f"{_band(w.band90_kpa)})",
            highlight=False,
            soft_wrap=True,
        )
    for t in result.tolerances:
        sd = f"{100 * t.sd:g} %" if t.unit == "fraction" else f"{t.sd:g} {t.unit}"
        console.print(
            f"tolerance {t.name}: sd {sd} per {t.per} - {t.source}",
            highlight=False,
            soft_wrap=True,
            markup=False,
        )
    for note in result.notes:
        console.print(f"note: {note}", highlight=False, soft_wrap=True, markup=False)


def _band(band: tuple[float, float] | None) -> str:
    return "nowhere" if band is None else f"{band[0]:.3f} to {band[1]:.3f} kPa"
