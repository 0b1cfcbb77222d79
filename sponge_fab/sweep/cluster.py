"""Where a sweep runs: a Dask ``LocalCluster`` (one single-threaded worker process per core, with a
memory limit each) or an existing cluster given by its scheduler address."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sponge_fab
from sponge_fab.errors import DesignError, StageError

INSTALL_HINT = "pip install 'sponge-fab[sweep]' (dask[distributed], pyarrow, bokeh)"
# BLAS/OpenMP threads per worker: one, so N workers use N cores and no more (NGSolve's task manager
# is set to one thread in the FE task itself: sponge_fab.sweep.evaluate).
ONE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MALLOC_TRIM_THRESHOLD_": "65536",
}


def require_dask() -> None:
    """Raise :class:`DesignError` (exit 2) naming the install command when Dask is missing."""
    try:
        import distributed  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as exc:
        raise DesignError(
            f"sweep needs the optional packages dask.distributed and pyarrow ({exc.name} "
            f"is missing): {INSTALL_HINT}"
        ) from None


@dataclass(frozen=True)
class ClusterInfo:
    """What the sweep runs on: scheduler address, dashboard link, workers and their memory limit."""

    scheduler: str
    dashboard: str | None
    workers: int
    memory_limit_bytes: int | None
    local: bool


@contextmanager
def dask_client(
    scheduler: str | None = None, workers: int | None = None
) -> Iterator[tuple[Any, ClusterInfo]]:
    """Yield ``(client, info)``: a client of the cluster at ``scheduler``, or of a new LocalCluster
    with ``workers`` processes (default: one per core), closed on exit."""
    require_dask()
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise StageError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            info = client.scheduler_info()
            ws = info.get("workers", {})
            if not ws:
                raise StageError(f"--scheduler {scheduler}: the cluster has no workers")
            limits = {w.get("memory_limit") for w in ws.values()}
            yield (
                client,
                ClusterInfo(
                    scheduler, _dashboard(client), len(ws), limits.pop() if len(limits) == 1 else None, False
                ),
            )
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    import psutil

    memory = int(psutil.virtual_memory().total / n)
    # the workers import the same sponge_fab as this process (a worktree or an installed copy)
    here = str(Path(sponge_fab.__path__[0]).resolve().parent)  # the folder that holds the package
    path = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH", "")) if p)
    with dask.config.set({"distributed.nanny.pre-spawn-environ": {**ONE_THREAD_ENV, "PYTHONPATH": path}}):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            memory_limit=memory,
            dashboard_address="127.0.0.1:0",
            host="127.0.0.1",
            silence_logs=logging.CRITICAL,
        )
    try:
        client = Client(cluster)
        try:
            yield client, ClusterInfo(cluster.scheduler_address, _dashboard(client), n, memory, True)
        finally:
            client.close()
    finally:
        cluster.close()


def _dashboard(client: Any) -> str | None:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return None
    return client.dashboard_link


def worker_memory(client: Any) -> dict[str, int]:
    """Resident memory (bytes) of each worker process, by worker address."""
    import psutil

    return client.run(lambda: psutil.Process().memory_info().rss)
