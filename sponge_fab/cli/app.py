"""The typer application and the one rule every command follows: user errors are one line.

Help is Click's plain style (``--fidelity [coarse|default|fine]``, ``--json``, ``TEXT``), built
without importing the CAD kernel, the FE solver or matplotlib: every command imports what it
needs inside its body.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from sponge_fab import __version__, interrupts
from sponge_fab.cli import signals
from sponge_fab.errors import DesignError, SpongeError, StageError


def _version(value: bool) -> None:
    if value:
        print(f"sponge-fab {__version__}")
        raise typer.Exit()


app = typer.Typer(
    name="sponge-fab",
    help="Design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).\n\n"
    "\b\nExample:\n  sponge-fab new gripper4x2 -o my.yaml && sponge-fab build my.yaml --no-fe",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode=None,
)


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Design, fabricate and validate inflatable soft porous metamaterials (SPoNGe)."""


# Piped or logged output has no terminal width; rich would wrap at 80 columns and cut the numbers
# in wide tables, so it gets a wide page instead (a terminal keeps its own width).
console = Console(width=None if sys.stdout.isatty() else 200)
err_console = Console(stderr=True)


def committed() -> tuple[Path, ...]:
    """The outputs this process has swapped into place so far."""
    atomic = sys.modules.get("sponge_fab.export.atomic")  # not imported yet: nothing written
    return atomic.committed_outputs() if atomic is not None else ()


def choice(values: Sequence[str]) -> str:
    """The help metavar of a closed set of values: ``[coarse|default|fine]``."""
    return "[" + "|".join(values) + "]"


def example(*lines: str, design: bool = True) -> str:
    """The help's closing paragraphs: what the ``DESIGN.yaml`` argument is (``design``), then example
    command lines kept as written (Click's ``\\b`` marker)."""
    arg = (
        "DESIGN.yaml: a design file (YAML); `sponge-fab templates` lists the bundled ones.\n\n"
        if design
        else ""
    )
    return arg + "\b\nExample:\n" + "\n".join(f"  {line}" for line in lines)


# Hidden from the argument list (typer would print it as ``DESIGN.yaml <path>``); the usage line
# shows it and :func:`example` says what it is.
DesignFile = Annotated[
    Path, typer.Argument(help="Design file (YAML).", metavar="DESIGN.yaml", show_default=False, hidden=True)
]
OutputDir = Annotated[
    Path,
    typer.Option(
        "-o",
        "--output",
        metavar="DIR",
        help="Output folder (replaced whole; must be new, empty, or an earlier sponge-fab output).",
    ),
]
JsonFlag = Annotated[bool, typer.Option("--json", help="Print JSON for scripts.")]
ForceFlag = Annotated[bool, typer.Option("--force", help="Replace files of the same names (kept otherwise).")]


def _interrupted(before: int, signum: int) -> NoReturn:
    signals.mark_reported()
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
        before, seen = len(committed()), len(signals.received())
        try:
            with interrupts.command():
                return fn(*args, **kwargs)
        except KeyboardInterrupt as exc:
            _interrupted(before, getattr(exc, "signum", signal.SIGINT))
        except Exception as exc:
            during = signals.unreported(seen)  # signals that arrived while this command ran, unreported
            if during:  # e.g. Ctrl-C inside a C extension's import: an ImportError
                _interrupted(before, during[-1])
            if not isinstance(exc, SpongeError):
                raise
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None

    return wrapper


def command_manifest(command: str, design: str, **fields: Any) -> dict[str, Any]:
    """What a command's ``manifest.json`` says besides its file list (which
    :func:`sponge_fab.export.atomic.write_manifest` adds, and which makes OUT an earlier
    sponge-fab output that the next run may replace)."""
    from sponge_fab.export.atomic import SCHEMA  # not export.manifest: that imports the CAD kernel

    return {"schema": SCHEMA, "command": command, "design": design, **fields}


def check_new_files(paths: Sequence[Path], force: bool = False) -> None:
    """The single-file rule, before any work: a file is written only where none is, unless the
    user asked with ``--force``; a folder or a path under a file is refused (one line, exit 2)."""
    for path in paths:
        name = f"-o {path}" if path == paths[0] else f"{path} (written beside -o {paths[0]})"
        if path.is_dir():
            raise DesignError(f"{name}: is a folder; give the name of a file to write")
        if not force and (path.exists() or path.is_symlink()):
            raise DesignError(f"{name}: the file exists and is kept; choose a new name or add --force")
        for parent in path.absolute().parents:
            if parent.exists():
                if not parent.is_dir():
                    raise DesignError(f"-o {path}: {parent} is a file, not a folder")
                break


def write_files(*outputs: tuple[Path, Callable[[Path], object]], force: bool = False) -> None:
    """Write each ``(path, writer)`` to a temporary file beside it, then move them all in place: a
    failure in any writer leaves no half-written file and the earlier files untouched. The rule of
    :func:`check_new_files` holds again at the move (a hard link, which never replaces): a file
    that appeared meanwhile is kept and none of these is written. The files get the usual mode
    0644 less the umask (``mkstemp`` makes them 0600)."""
    check_new_files([path for path, _ in outputs], force)
    from sponge_fab.export.atomic import current_umask

    umask = current_umask()
    temps: list[Path] = []
    placed: list[Path] = []
    try:
        for path, write in outputs:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
            os.close(fd)
            temps.append(Path(name))
            write(temps[-1])
            os.chmod(temps[-1], 0o644 & ~umask)
        for (path, _), tmp in zip(outputs, temps, strict=True):
            if force:
                os.replace(tmp, path)
                continue
            try:
                os.link(tmp, path)
            except FileExistsError:
                for done in placed:
                    done.unlink(missing_ok=True)
                raise StageError(
                    f"-o {path}: a file of that name appeared while the command ran and is kept; "
                    "nothing was written"
                ) from None
            placed.append(path)
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
