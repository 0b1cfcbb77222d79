"""Write a whole output folder or nothing: build in a temp folder beside OUT, swap it in at the end.

A failure (any exception) removes the temp folder and leaves an earlier OUT exactly as it was.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from sponge_fab.errors import DesignError, StageError

MANIFEST_NAME = "manifest.json"


def check_output_dir(out: str | Path) -> Path:
    """Refuse an OUT that we must not replace: a file, or a non-empty folder that is not a
    sponge-fab output (no ``manifest.json``). Returns OUT as a :class:`Path`.

    Raises :class:`DesignError` (exit 2) naming the folder and the rule.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DesignError(f"-o {out}: exists and is not a folder; choose a folder to write into")
    if out.is_dir() and any(out.iterdir()) and not (out / MANIFEST_NAME).is_file():
        raise DesignError(
            f"-o {out}: folder is not empty and holds no {MANIFEST_NAME}, so it is not an earlier "
            "sponge-fab output; choose an empty or new folder"
        )
    return out


@contextmanager
def atomic_output_dir(out: str | Path) -> Iterator[Path]:
    """Yield a fresh temp folder beside ``out``; on success it replaces ``out`` in one rename.

    On any exception the temp folder is removed and ``out`` is untouched; an ``OSError`` (disk
    full, permissions, a folder that cannot be created) becomes a :class:`StageError` (exit 1).
    ``out`` is checked with :func:`check_output_dir` first (before any work
    is done).
    """
    out = check_output_dir(out)
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise StageError(f"-o {out}: cannot create the output folder ({exc.strerror})") from None
    try:
        yield tmp
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise StageError(f"{out}: writing the output failed ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        _swap_in(tmp, out.absolute())
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise StageError(f"{out}: cannot move the finished output into place ({exc.strerror})") from None


def _swap_in(tmp: Path, out: Path) -> None:
    os.chmod(tmp, 0o755)  # mkdtemp makes it private; an output folder is an ordinary folder
    if not out.exists():
        os.replace(tmp, out)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
    os.rmdir(old)
    os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        os.replace(old, out)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    shutil.rmtree(old, ignore_errors=True)
