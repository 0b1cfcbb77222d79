"""Ctrl-C and SIGTERM on the command line: quiet during start-up, an exception afterwards.

During start-up (imports, nothing written yet) either signal ends the process at once with
``interrupted`` and exit 128 + signal number, instead of a KeyboardInterrupt traceback from
inside some import. Once the command runs, both raise :class:`KeyboardInterrupt` (SIGTERM as
its subclass :class:`Terminated`), so an output being written is removed as on any failure.
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType

HANDLED = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C; ``signum`` gives the exit code 128 + signum."""

    signum = signal.SIGTERM


def _quit_now(signum: int, frame: FrameType | None) -> None:
    sys.stderr.write("interrupted\n")
    sys.stderr.flush()
    os._exit(128 + signum)  # nothing has been written yet: there is nothing to clean up


_received: list[int] = []
_reported_upto = [0]  # the signals received before this index have been reported by a command


def received() -> list[int]:
    """The signals that arrived since :func:`ready` (an interrupt may surface as another error,
    e.g. an ImportError from a C extension interrupted while it loads)."""
    return list(_received)


def mark_reported() -> None:
    """A command has reported the signals received so far to the user (and chose the exit code)."""
    _reported_upto[0] = len(_received)


def unreported(since: int = 0) -> list[int]:
    """Signals received after index ``since`` of :func:`received` that no command reported: one
    that landed outside a command (Typer's argument parsing turns it into a silent exit 130)."""
    return _received[max(since, _reported_upto[0]) :]


def _raise(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)
    if signum == signal.SIGTERM:
        raise Terminated()
    raise KeyboardInterrupt()


def quiet_until_ready() -> None:
    """Install the start-up handlers (call first thing, before the heavy imports)."""
    for s in HANDLED:
        signal.signal(s, _quit_now)


def ready() -> None:
    """From now on SIGINT and SIGTERM raise KeyboardInterrupt / Terminated."""
    for s in HANDLED:
        signal.signal(s, _raise)


def ignore() -> None:
    """Ignore SIGINT and SIGTERM (the command is over; only shutdown is left)."""
    for s in HANDLED:
        signal.signal(s, signal.SIG_IGN)
