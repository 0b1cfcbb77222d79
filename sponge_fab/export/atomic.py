"""Write a whole output folder or nothing: build in a temp folder beside OUT, swap it in at the end.

A failure (any exception) removes the temp folder and leaves an earlier OUT exactly as it was.
OUT is replaced only when it is new, empty, or an earlier sponge-fab output recognised by its
content: a sponge-fab ``manifest.json`` whose ``files`` list names every file in the folder, each
unchanged since it was written (see :func:`check_output_dir`).
"""

from __future__ import annotations

import ctypes
import errno
import hashlib
import json
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import Any

from sponge_fab import interrupts
from sponge_fab.errors import DesignError, StageError

MANIFEST_NAME = "manifest.json"
MANIFEST_SCHEMA_PREFIX = "sponge-fab/manifest/"  # what a later run reads (_listed_files)
SCHEMA = MANIFEST_SCHEMA_PREFIX + "1"  # what every manifest sponge-fab writes says
MAX_MANIFEST_BYTES = 64 << 20  # far above any real manifest; a bigger one is not ours
_SHA256 = re.compile(r"^[0-9a-f]{64}$")


def sha256_file(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def list_files(folder: Path) -> list[dict[str, Any]]:
    """Every regular file under ``folder`` except ``manifest.json`` itself, sorted by path: the
    ``files`` list of a manifest (``path`` relative, ``/``-separated; ``sha256``; ``bytes``)."""
    folder = Path(folder)
    out = []
    for rel, kind in _entries(folder):
        if kind != "file":
            raise StageError(f"{folder / rel}: the output holds a {kind}; only regular files are written")
        if rel != MANIFEST_NAME:
            path = folder / rel
            out.append({"path": rel, "sha256": sha256_file(path), "bytes": path.stat().st_size})
    return sorted(out, key=lambda e: e["path"])


SELF_KEY = "manifest_sha256"  # the manifest's own content, so that an edit to it is seen too


def _self_digest(data: dict[str, Any]) -> str:
    """SHA-256 of the manifest's content without its own digest (canonical JSON: a re-indented
    file reads the same, a changed value does not)."""
    rest = {k: v for k, v in data.items() if k != SELF_KEY}
    return hashlib.sha256(json.dumps(rest, sort_keys=True, allow_nan=False).encode()).hexdigest()


def write_manifest(folder: Path, data: dict[str, Any]) -> Path:
    """Write ``folder/manifest.json``, last: ``data`` with ``files`` (every other file in the
    folder with its SHA-256, how a later run recognises the folder as an earlier output it may
    replace) and ``manifest_sha256`` (the digest of the rest, so that an edit to the manifest
    itself is kept too). Sorted keys, indented; NaN or infinity is a :class:`StageError`."""
    path = Path(folder) / MANIFEST_NAME
    data = {**data, "files": list_files(Path(folder))}
    try:
        data[SELF_KEY] = _self_digest(data)
        text = json.dumps(data, indent=2, sort_keys=True, allow_nan=False)
    except ValueError as exc:  # NaN or infinity: not JSON, and never a figure to hand on
        raise StageError(f"{MANIFEST_NAME}: {exc}") from None
    path.write_text(text + "\n")
    return path


def _entries(folder: Path) -> Iterator[tuple[str, str]]:
    """``(relative path, kind)`` of everything under ``folder``, lazily; kind is ``file``,
    ``empty folder``, ``symbolic link`` or ``special file``. Symbolic links are not followed."""
    stack = [Path(folder)]
    while stack:
        here = stack.pop()
        with os.scandir(here) as it:
            children = sorted(it, key=lambda e: e.name)
        if not children and here != Path(folder):
            yield here.relative_to(folder).as_posix(), "empty folder"
        for e in children:
            rel = Path(e.path).relative_to(folder).as_posix()
            if e.is_symlink():
                yield rel, "symbolic link"
            elif e.is_dir(follow_symlinks=False):
                stack.append(Path(e.path))
            elif e.is_file(follow_symlinks=False):
                yield rel, "file"
            else:
                yield rel, "special file"


class OutputRefused(DesignError):
    """OUT may not be replaced: ``why`` says which rule it breaks."""

    def __init__(self, out: Path, why: str) -> None:
        super().__init__(f"-o {out}: {why}; choose a new or empty folder (nothing was touched)")
        self.why = why


def _refuse(out: Path, why: str) -> OutputRefused:
    return OutputRefused(out, why)


def _listed_files(out: Path) -> dict[str, str]:
    """The ``files`` list of ``out/manifest.json`` as ``{path: sha256}``; raises DesignError if the
    file is not a sponge-fab manifest with a complete file list."""
    path = out / MANIFEST_NAME
    not_ours = f"its {MANIFEST_NAME} is not a sponge-fab manifest"
    if path.is_symlink() or not path.is_file():
        raise _refuse(
            out,
            f"folder is not empty and holds no {MANIFEST_NAME}, so it is not an earlier sponge-fab output",
        )
    if path.stat().st_size > MAX_MANIFEST_BYTES:
        raise _refuse(out, f"{not_ours} (larger than {MAX_MANIFEST_BYTES >> 20} MB)")
    try:
        data = json.loads(path.read_bytes())
    except (ValueError, RecursionError, OSError):  # JSON and decode errors are ValueErrors
        raise _refuse(out, f"{not_ours} (not readable JSON)") from None
    schema = data.get("schema") if isinstance(data, dict) else None
    if not isinstance(schema, str) or not schema.startswith(MANIFEST_SCHEMA_PREFIX):
        raise _refuse(out, f"{not_ours} (no schema {MANIFEST_SCHEMA_PREFIX}...)")
    own = data.get(SELF_KEY)  # absent in outputs of sponge-fab before 2026-12-25
    if own is not None and own != _self_digest(data):
        raise _refuse(
            out,
            f"its {MANIFEST_NAME} was changed since sponge-fab wrote it, so replacing the folder "
            "would lose the change",
        )
    files = data.get("files")
    if not isinstance(files, list):
        raise _refuse(
            out,
            f"its {MANIFEST_NAME} has no file list (an older sponge-fab output?), so "
            "what the folder holds cannot be told apart from your own files",
        )
    listed = {}
    for e in files:
        rel = e.get("path") if isinstance(e, dict) else None
        digest = e.get("sha256") if isinstance(e, dict) else None
        if (
            not isinstance(rel, str)
            or not isinstance(digest, str)
            or not _SHA256.match(digest)
            or not _is_plain_relative(rel)
        ):
            raise _refuse(out, f"{not_ours} (a malformed entry in 'files')")
        listed[rel] = digest
    return listed


def _is_plain_relative(rel: str) -> bool:
    p = PurePosixPath(rel)
    return (
        bool(rel)
        and not p.is_absolute()
        and p.as_posix() == rel
        and ".." not in p.parts
        and "." not in p.parts
        and "\\" not in rel
    )


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
    except (ValueError, OSError):
        return False
    return True


def check_output_dir(out: str | Path, protect: Iterable[str | Path] = ()) -> Path:
    """Refuse an OUT that must not be replaced. Returns OUT as a :class:`Path`.

    OUT may be new, an empty folder, or an earlier sponge-fab output: a folder whose
    ``manifest.json`` is a sponge-fab manifest listing every file the folder holds (each still
    with the SHA-256 it was written with). Anything else is refused: a file, a symbolic link, a
    folder holding ``protect`` (the design file), or a folder holding any file, link or empty
    folder the manifest does not list, or a listed file that was changed since. Nothing is
    touched. Raises :class:`DesignError` (exit 2) naming the folder and the rule.
    """
    out = Path(out)
    if out.is_symlink():
        raise _refuse(out, f"is a symbolic link (to {os.readlink(out)}); give the real folder")
    if out.exists() and not out.is_dir():
        raise _refuse(out, "exists and is not a folder")
    for p in protect:
        if _inside(Path(p), out):
            raise _refuse(out, f"holds the design file {p}, which replacing the folder would delete")
    if not out.is_dir():
        for parent in out.absolute().parents:
            if parent.exists() or parent.is_symlink():
                if not parent.is_dir():
                    raise _refuse(out, f"{parent} is not a folder")
                break
        return out
    try:
        if not out.stat().st_mode & stat.S_IWUSR:
            raise _refuse(
                out, f"is read-only (mode {stat.S_IMODE(out.stat().st_mode):o}), so it is kept as it is"
            )
        if not any(out.iterdir()):
            return out
        listed = _listed_files(out)
        for rel, kind in _entries(out):
            if rel == MANIFEST_NAME and kind == "file":
                continue
            if kind != "file" or rel not in listed:
                raise _refuse(
                    out,
                    f"holds {rel!r} ({kind}), which its {MANIFEST_NAME} does not list, "
                    "so replacing the folder would delete it",
                )
            if sha256_file(out / rel) != listed[rel]:
                raise _refuse(
                    out,
                    f"{rel!r} was changed since sponge-fab wrote it, so replacing the "
                    "folder would lose the change",
                )
    except OSError as exc:
        raise _refuse(out, f"cannot be read ({exc.strerror or exc})") from None
    return out


# Temporaries beside OUT: ".sfab-<tag>-<pid>-<random>.partial" (the folder being written) and
# ".old" (an earlier OUT moved aside during a swap without RENAME_EXCHANGE). Short, whatever the
# length of OUT's name; <tag> ties them to OUT, <pid> to the run, so a later run removes only its
# own OUT's temporaries, and only those whose run is gone.
_TEMP = re.compile(r"^\.sfab-([0-9a-f]{8})-(\d+)-[a-z0-9_]+\.(partial|old)$")
_committed: list[Path] = []  # outputs swapped in by this process (see committed_outputs)


def _tag(out: Path) -> str:
    return hashlib.sha256(out.name.encode("utf-8", "surrogateescape")).hexdigest()[:8]


def committed_outputs() -> tuple[Path, ...]:
    """Every OUT this process swapped into place, in order: an interrupt that arrives after an
    output was swapped in did not stop that output being written."""
    return tuple(_committed)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_temporaries(out: str | Path) -> list[str]:
    """Remove the temporaries an earlier, killed run left beside ``out`` (only ours, by name, and
    only those whose process is gone). If ``out`` itself is missing and such a run left the
    earlier output moved aside (``.old``), it is put back first. Returns the names removed."""
    out = Path(out).absolute()
    parent, tag = out.parent, _tag(out)
    try:
        names = sorted(os.listdir(parent))
    except OSError:
        return []
    stale = []
    for name in names:
        m = _TEMP.match(name)
        if m and m.group(1) == tag and not _alive(int(m.group(2))):
            stale.append((name, m.group(3)))
    legacy = re.compile(rf"^\.{re.escape(out.name)}\.[a-z0-9_]{{8}}\.(partial|old)$")  # before 0.x
    stale += [(name, m.group(1)) for name in names if (m := legacy.match(name))]
    removed = []
    for name, kind in sorted(stale, key=lambda e: e[1] != "old"):
        path = parent / name
        if path.is_symlink() or not path.is_dir():
            continue
        if kind == "old" and not os.path.lexists(out):
            os.replace(path, out)  # the swap was killed half-way: the earlier output comes back
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(name)
    return removed


def _mkdirs(parent: Path) -> list[Path]:
    """Create ``parent`` and its missing ancestors; return those created, deepest first."""
    missing = []
    p = parent
    while not p.exists():
        missing.append(p)
        p = p.parent
    parent.mkdir(parents=True, exist_ok=True)
    return missing


def _remove_created(created: list[Path]) -> None:
    for p in created:
        try:
            p.rmdir()
        except OSError:
            break  # something else was put there meanwhile: keep it


@contextmanager
def atomic_output_dir(out: str | Path, protect: Iterable[str | Path] = ()) -> Iterator[Path]:
    """Yield a fresh temp folder beside ``out``; on success it replaces ``out`` in one rename.

    On any exception (an interrupt included) the temp folder and any parent folders created for
    it are removed and ``out`` is untouched; an ``OSError`` (disk full, permissions) becomes a
    :class:`StageError` (exit 1). ``out`` is checked with :func:`check_output_dir` first (before
    any work is done), and temporaries of earlier killed runs beside it are cleaned up.
    """
    protect = tuple(protect)  # checked three times: at the start, after the clean-up, at the swap
    out = check_output_dir(out, protect)
    parent = out.absolute().parent
    try:
        created = _mkdirs(parent)
    except OSError as exc:
        raise StageError(f"-o {out}: cannot create the output folder ({exc.strerror})") from None
    try:
        clean_stale_temporaries(out)
        check_output_dir(out, protect)  # a restored earlier output is checked like any other
        tmp = Path(
            tempfile.mkdtemp(prefix=f".sfab-{_tag(out)}-{os.getpid()}-", suffix=".partial", dir=parent)
        )
    except OSError as exc:
        _remove_created(created)
        raise StageError(f"-o {out}: cannot create the output folder ({exc.strerror})") from None
    except BaseException:
        _remove_created(created)
        raise
    try:
        yield tmp
        interrupts.deliver_lost()  # a Ctrl-C that a library swallowed: the output is not swapped in
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_created(created)
        raise StageError(f"{out}: writing the output failed ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_created(created)
        raise
    try:
        with interrupts.held():
            # the rule again, at the swap: a file saved into OUT while the command ran is kept
            check_output_dir(out, protect)
            _swap_in(tmp, out.absolute())
            _committed.append(out)
    except OutputRefused as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise StageError(
            f"-o {out}: {exc.why} (it changed while the command ran); the folder was kept as it is "
            "and the new output was not written"
        ) from None
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise StageError(f"{out}: cannot move the finished output into place ({exc.strerror})") from None


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``); False if the
    system or the file system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    res = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def current_umask() -> int:
    """The process's umask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _swap_in(tmp: Path, out: Path) -> None:
    """Put ``tmp`` at ``out``. An earlier ``out`` is checked once more after it was moved aside (a
    file written into it in the last instant, by a program that had it open, is caught there) and
    put back, with :class:`OutputRefused`, if it now holds anything of the user's."""
    os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp makes it private; an output is an ordinary folder
    if not out.exists():
        os.replace(tmp, out)
        return
    if _exchange(tmp, out):  # tmp now holds the earlier output
        try:
            check_output_dir(tmp)
        except OutputRefused:
            _exchange(tmp, out)  # back as it was; tmp holds the new output again
            raise
        shutil.rmtree(tmp, ignore_errors=True)
        return
    old = tmp.with_name(tmp.name.removesuffix(".partial") + ".old")
    os.replace(out, old)
    try:
        check_output_dir(old)
        os.replace(tmp, out)
    except BaseException:
        os.replace(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)
