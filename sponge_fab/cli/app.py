"""The typer application and the one rule every command follows: user errors are one line."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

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


def user_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Show a :class:`SpongeError` as ``error: ...`` on stderr and exit with its code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except SpongeError as exc:
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            sys.stderr.write("interrupted\n")
            raise typer.Exit(130) from None

    return wrapper
