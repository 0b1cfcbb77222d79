"""Ctrl-C and SIGTERM inside the work: held back where they must wait, never lost.

A light module (no heavy imports) that the library and the command line share:

* :func:`held` holds the signals back around a write that must land whole (the output folder's
  swap in :mod:`sponge_fab.export.atomic`, the inflation's per-state files) and around the
  imports of compiled libraries (see :mod:`sponge_fab.cli.signals`);
* the record of the signals the command line's handler turned into :class:`KeyboardInterrupt`,
  so that one a library swallowed (trimesh's optional imports catch ``BaseException``) is raised
  again at the next stage or before the output is swapped in (:func:`deliver_lost`), instead of
  the command running on to the end as if nothing had come.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

HELD = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C; ``signum`` gives the exit code 128 + signum."""

    signum = signal.SIGTERM


_received: list[int] = []  # every signal the command line's handler raised, in order
_reported_upto = [0]  # the signals received before this index have been reported by a command
_command_from: list[int | None] = [None]  # index of _received where the running command began


def record(signum: int) -> KeyboardInterrupt:
    """Note a signal that the command line's handler is about to raise; the exception to raise."""
    _received.append(signum)
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def received() -> list[int]:
    """The signals the command line's handler raised so far (an interrupt may surface as another
    error, e.g. an ImportError from a C extension interrupted while it loads)."""
    return list(_received)


def mark_reported() -> None:
    """A command has reported the signals received so far to the user (and chose the exit code)."""
    _reported_upto[0] = len(_received)


def unreported(since: int = 0) -> list[int]:
    """Signals received after index ``since`` of :func:`received` that no command reported."""
    return _received[max(since, _reported_upto[0]) :]


@contextmanager
def command() -> Iterator[None]:
    """The span of one command: :func:`deliver_lost` acts only inside it, on its own signals."""
    outer = _command_from[0]
    _command_from[0] = len(_received)
    try:
        yield
    finally:
        _command_from[0] = outer


def deliver_lost() -> None:
    """Raise again a signal that arrived during the running command but whose KeyboardInterrupt
    never reached it (a library caught it). Called where the work goes on normally (a stage
    starting, the output about to be swapped in), so an interrupt on its way is never doubled:
    while one propagates, these places are not reached. Outside a command it does nothing."""
    since = _command_from[0]
    if since is None:
        return
    lost = unreported(since)
    if lost:
        raise Terminated() if lost[-1] == signal.SIGTERM else KeyboardInterrupt()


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
