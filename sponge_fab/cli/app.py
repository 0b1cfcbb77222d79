"""The typer application and the one rule every command follows: user errors are one line."""

from __future__ import annotations

import functools
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console

from sponge_fab.cli import signals
from sponge_fab.errors import SpongeError

app = typer.Typer(
    name="sponge-fab",
    help="Design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
console = Console()

DesignFile = Annotated[Path, typer.Argument(help="Design file (YAML).")]
OutputDir = Annotated[Path, typer.Option(
    "-o", "--output", help="Output folder (replaced whole; must be new, empty, or an earlier "
    "sponge-fab output).")]
err_console = Console(stderr=True)


def committed() -> tuple[Path, ...]:
    """The outputs this process has swapped into place so far."""
    atomic = sys.modules.get("sponge_fab.export.atomic")  # not imported yet: nothing written
    return atomic.committed_outputs() if atomic is not None else ()


def _interrupted(before: int, signum: int) -> NoReturn:
    done = committed()[before:]
    if done:  # the signal came after the output was swapped in: it is complete
        sys.stderr.write(f"stopped after writing {done[-1]} (the output is complete)\n")
        raise typer.Exit(0) from None
    sys.stderr.write("interrupted\n")
    raise typer.Exit(128 + signum) from None


def user_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Show a :class:`SpongeError` as ``error: ...`` on stderr and exit with its code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        before = len(committed())
        try:
            return fn(*args, **kwargs)
        except KeyboardInterrupt as exc:
            _interrupted(before, getattr(exc, "signum", signal.SIGINT))
        except Exception as exc:
            if signals.received():  # e.g. Ctrl-C inside a C extension's import: an ImportError
                _interrupted(before, signals.received()[-1])
            if not isinstance(exc, SpongeError):
                raise
            err_console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None

    return wrapper
