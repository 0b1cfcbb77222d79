"""Command-line interface: thin wrappers over the library, one module per command.

Each module registers its commands on the one typer app; heavy libraries (CAD kernel, NGSolve)
are imported inside the commands so that ``--help`` and ``predict`` start fast.
"""
# ruff: noqa: E402  (the signal handlers go in before the other imports)

import os
import sys

from sponge_fab.cli import signals as _signals

_signals.quiet_until_ready()  # before the imports below (typing too): Ctrl-C there gives no traceback

from typing import Any, NoReturn

from sponge_fab.cli import analytical as _analytical  # noqa: F401  (predict, map)
from sponge_fab.cli import body as _body  # noqa: F401  (body)
from sponge_fab.cli import build as _build  # noqa: F401  (build)
from sponge_fab.cli import export_fe as _export_fe  # noqa: F401  (export-fe)
from sponge_fab.cli import inflate as _inflate  # noqa: F401  (inflate)
from sponge_fab.cli import molds as _molds  # noqa: F401  (molds)
from sponge_fab.cli import planning as _planning  # noqa: F401  (design, schedule)
from sponge_fab.cli import sweep as _sweep  # noqa: F401  (sweep, tolerance)
from sponge_fab.cli import templates as _templates  # noqa: F401  (templates, new)
from sponge_fab.cli import validate as _validate  # noqa: F401  (validate)
from sponge_fab.cli.app import app, committed


def _exit_after_a_signal(code: int) -> NoReturn:
    """End the process with ``code`` once a signal has been handled and reported. Not through
    the interpreter's own exit: a C extension that ran Python code while the KeyboardInterrupt
    was raised (seen in 2 of 40 kill-test runs) leaves CPython's "unhandled KeyboardInterrupt"
    flag set, and the interpreter then kills itself with SIGINT after the command's clean exit
    (status -2 in place of 130, or of 0 when the output was complete). The command has already
    cleaned up; only the buffered output is left to flush."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def _outside_a_command(signum: int, before: int) -> NoReturn:
    _signals.ignore()
    done = committed()[before:]  # outputs this run completed
    if not done:
        sys.stderr.write("interrupted\n")
    _exit_after_a_signal(0 if done else 128 + signum)


def _usage_error() -> Any:
    """Click's exception for bad command lines (typer >= 0.22 carries its own copy of Click)."""
    import importlib

    try:
        return importlib.import_module("typer._click.exceptions").ClickException
    except ImportError:  # an older typer, on Click itself
        return importlib.import_module("click.exceptions").ClickException


def main() -> None:
    """Entry point of the ``sponge-fab`` console script.

    A bad command line (an unknown option, an integer option out of its range, a missing or
    unreadable argument) is one line, ``error: ...`` and exit 2, as every other refusal: Click's
    usage block is not printed (``sponge-fab COMMAND --help`` shows the usage)."""
    _signals.ready()
    start, before = len(_signals.received()), len(committed())  # earlier in-process runs' are theirs
    usage_error = _usage_error()
    try:
        code = app(standalone_mode=False)
    except KeyboardInterrupt as exc:  # outside a command (argument parsing, or after it returned)
        _outside_a_command(getattr(exc, "signum", 2), before)
    except usage_error as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # no arguments at all: the help, as Click shows it
            exc.show()
            sys.exit(exc.exit_code)
        ctx = getattr(exc, "ctx", None)
        command = ctx.info_name if ctx is not None and ctx.parent is not None else None
        hint = f"; see sponge-fab {command} --help" if command else "; see sponge-fab --help"
        sys.stderr.write(f"error: {exc.format_message().rstrip('.')}{hint}\n")
        sys.exit(exc.exit_code)
    finally:
        _signals.ignore()  # the command is over: a late signal during shutdown changes nothing
    late = _signals.unreported(start)
    if late and code == 130:  # Typer turned a signal during its parsing into a silent exit 130
        _outside_a_command(late[-1], before)
    code = code if isinstance(code, int) else 0
    if len(_signals.received()) > start:  # a signal came and the command reported it
        _exit_after_a_signal(code)
    sys.exit(code)
