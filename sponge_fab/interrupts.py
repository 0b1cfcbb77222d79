"""Holding Ctrl-C and SIGTERM back around a write that must land whole.

A light module (no heavy imports), for the output folder's swap (:mod:`sponge_fab.export.atomic`)
and the inflation's per-state files (``sponge-fab inflate``)."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

HELD = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the block runs: each arrives right after it, to the
    handler that was in place before. Python runs signal handlers in the main thread whichever
    thread the signal reaches (NGSolve's and the solvers' threads do not block signals), so the
    handlers are swapped for a recorder rather than the signals masked. Outside the main thread
    (where handlers cannot be set) the block runs unguarded."""
    pending: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        pending.append(signum)

    try:
        previous = {s: signal.signal(s, record) for s in HELD}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in dict.fromkeys(pending):  # each signal once, in the order they came
            signal.raise_signal(signum)
