"""Ctrl-C and SIGTERM on the command line: quiet during start-up, an exception afterwards.

During start-up (imports, nothing written yet) either signal ends the process at once with
``interrupted`` and exit 128 + signal number, instead of a KeyboardInterrupt traceback from
inside some import. Once the command runs, both raise :class:`KeyboardInterrupt` (SIGTERM as
its subclass :class:`Terminated`), so an output being written is removed as on any failure.
"""

from __future__ import annotations

import builtins
import os
import signal
import sys
from types import FrameType

from sponge_fab.interrupts import Terminated, held, mark_reported, received, record, unreported

__all__ = ["HANDLED", "Terminated", "mark_reported", "ready", "received", "unreported"]

HANDLED = (signal.SIGINT, signal.SIGTERM)


def _quit_now(signum: int, frame: FrameType | None) -> None:
    sys.stderr.write("interrupted\n")
    sys.stderr.flush()
    os._exit(128 + signum)  # nothing has been written yet: there is nothing to clean up


def _raise(signum: int, frame: FrameType | None) -> None:
    raise record(signum)


# Compiled libraries whose import a signal must not cut short: an exception raised inside a C
# extension's initialisation (VTK's, loaded by cadquery, calls back into Python) can crash the
# interpreter (SIGSEGV, exit 139), and trimesh's optional imports swallow it. Their imports run
# with the signals held; a Ctrl-C then acts as soon as the import is done (about 1.5 s at most,
# for cadquery with OCP and VTK).
COMPILED = frozenset(
    {
        "cadquery",
        "OCP",
        "vtkmodules",
        "vtk",
        "ngsolve",
        "netgen",
        "pyngcore",
        "gmsh",
        "manifold3d",
        "trimesh",
        "scipy",
        "matplotlib",
        "cvxopt",
        "meshio",
        "pyarrow",
        "dask",
        "distributed",
    }
)
_plain_import = builtins.__import__


def _held_import(name, globals=None, locals=None, fromlist=(), level=0):  # noqa: A002 (as __import__)
    if level == 0 and name not in sys.modules and name.partition(".")[0] in COMPILED:
        with held():
            return _plain_import(name, globals, locals, fromlist, level)
    return _plain_import(name, globals, locals, fromlist, level)


def quiet_until_ready() -> None:
    """Install the start-up handlers (call first thing, before the heavy imports)."""
    for s in HANDLED:
        signal.signal(s, _quit_now)


def ready() -> None:
    """From now on SIGINT and SIGTERM raise KeyboardInterrupt / Terminated."""
    for s in HANDLED:
        signal.signal(s, _raise)
    builtins.__import__ = _held_import


def ignore() -> None:
    """Ignore SIGINT and SIGTERM (the command is over; only shutdown is left)."""
    for s in HANDLED:
        signal.signal(s, signal.SIG_IGN)
