"""Reading design files: YAML in, a validated :class:`Design` out, or one clear error line.

A design file is read defensively, because it may be anything: only a regular file of at most
:data:`MAX_FILE_BYTES`, UTF-8 text, at most :data:`MAX_DEPTH` levels of nesting and
:data:`MAX_NODES` values once every YAML alias is expanded (so an alias bomb is refused before
it is expanded), and no key given twice.
"""

from __future__ import annotations

import difflib
import os
import stat
import typing
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from sponge_fab.design.model import Design
from sponge_fab.errors import DesignError

MAX_FILE_BYTES = 1 << 20  # a real design file is a few kB
MAX_NODES = 100_000  # values after alias expansion; a 64 x 64 matrix with actuation is ~13,000
MAX_DEPTH = 20
SHOW_CHARS = 80  # a value quoted in a message is cut to this length


def show(value: Any) -> str:
    """``repr(value)`` cut to :data:`SHOW_CHARS` characters (a value quoted in a message)."""
    text = repr(value) if not isinstance(value, list | dict | tuple) else _short_repr(value)
    return text if len(text) <= SHOW_CHARS else text[: SHOW_CHARS - 3] + "..."


def _short_repr(value: Any) -> str:
    # repr() of a huge (aliased) structure would build it all; only its opening is needed
    if isinstance(value, dict):
        head = [f"{show(k)}: {show(v)}" for k, v in list(value.items())[:4]]
        return "{" + ", ".join(head) + (", ...}" if len(value) > 4 else "}")
    head = [show(v) for v in list(value)[:4]]
    return "[" + ", ".join(head) + (", ...]" if len(value) > 4 else "]")


class _Loader(yaml.SafeLoader):
    """The safe loader, refusing a key given twice in one mapping."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                continue  # the base class reports an unhashable key
            if key in seen:
                line = key_node.start_mark.line + 1
                raise DesignError(
                    f"key {show(key)} is given twice (lines {seen[key]} and {line}); give each key once"
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


def _read_text(path: Path) -> str:
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise DesignError(f"{path}: cannot read design file ({exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise DesignError(f"{path}: not a regular file; give a design file (YAML text)")
        if st.st_size > MAX_FILE_BYTES:
            raise DesignError(f"{path}: {st.st_size} bytes; a design file is at most {MAX_FILE_BYTES} bytes")
        with os.fdopen(fd, "rb", closefd=False) as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise DesignError(f"{path}: cannot read design file ({exc.strerror})") from None
    finally:
        os.close(fd)
    if len(raw) > MAX_FILE_BYTES:
        raise DesignError(f"{path}: more than {MAX_FILE_BYTES} bytes; a design file is a short text")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DesignError(
            f"{path}: not UTF-8 text (byte {exc.start}: {raw[exc.start]:#04x}); save the "
            "design file as UTF-8 (a binary or UTF-16 file cannot be read)"
        ) from None


def _check_size(root: yaml.Node) -> None:
    """Refuse a node graph deeper than MAX_DEPTH or larger than MAX_NODES once aliases are
    expanded (counted with shared sub-graphs counted once per use, without expanding them)."""
    sizes: dict[int, int] = {}
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 1, False)]
    on_path: set[int] = set()
    while stack:
        node, depth, done = stack.pop()
        if depth > MAX_DEPTH:
            raise DesignError(f"nested more than {MAX_DEPTH} levels deep; a design is a few levels")
        kids = (
            [n for pair in node.value for n in pair]
            if isinstance(node, yaml.MappingNode)
            else (node.value if isinstance(node, yaml.SequenceNode) else [])
        )
        if done:
            on_path.discard(id(node))
            sizes[id(node)] = 1 + sum(sizes[id(k)] for k in kids)
            if sizes[id(node)] > MAX_NODES:
                raise DesignError(
                    f"more than {MAX_NODES} values once YAML aliases are expanded "
                    "(an alias bomb?); a design is a few hundred"
                )
            continue
        if id(node) in sizes:
            continue
        if id(node) in on_path:
            raise DesignError("a YAML alias refers to a value that contains it")
        on_path.add(id(node))
        stack.append((node, depth, True))
        stack.extend((k, depth + 1, False) for k in kids if id(k) not in sizes)


def load_design(path: str | Path) -> Design:
    """Parse and validate the design file at ``path``.

    Raises :class:`DesignError` (one line naming the key, the value and the rule).
    """
    path = Path(path)
    text = _read_text(path)
    try:
        loader = _Loader(text)
        try:
            root = loader.get_single_node()
            if root is not None:
                _check_size(root)
            data = loader.construct_document(root) if root is not None else None
        finally:
            loader.dispose()
    except yaml.reader.ReaderError as exc:
        what = "a NUL byte" if exc.character in ("\0", 0) else f"the character {exc.character!r}"
        raise DesignError(f"{path}: not a YAML text: {what} at position {exc.position}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise DesignError(f"{path}: malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise DesignError(f"{path}: nested too deeply; a design is a few levels") from None
    except DesignError as exc:
        raise DesignError(f"{path}: {exc}") from None
    if not isinstance(data, dict):
        raise DesignError(f"{path}: a design file must be a YAML mapping of keys to values")
    return design_from_dict(data, source=str(path))


def design_from_dict(data: dict[str, Any], source: str = "design") -> Design:
    """Validate a design given as a plain mapping (as read from YAML)."""
    bad_key = next((k for k in data if not isinstance(k, str)), None)
    if bad_key is not None:
        raise DesignError(f"{source}: key {show(bad_key)} is not a name; keys are words such as 'rows'")
    try:
        return Design.model_validate(data)
    except ValidationError as exc:
        raise DesignError(f"{source}: {format_validation_error(exc, model=Design)}") from None
    except RecursionError:
        raise DesignError(f"{source}: nested too deeply") from None


def format_validation_error(
    exc: ValidationError, prefix: str = "", model: type[BaseModel] | None = None
) -> str:
    """Turn pydantic's first error into ``key = value: rule`` (the value cut to 80 characters). A
    missing or unknown key names its likely misspelling ("did you mean"), looked for among the other
    keys pydantic found missing or unknown at the same level and among ``model``'s fields there."""
    err = exc.errors(include_url=False)[0]
    loc = prefix + ".".join(str(p) for p in err["loc"])
    msg = err["msg"].removeprefix("Value error, ")
    kind = err["type"]
    if kind in ("missing", "extra_forbidden"):
        return _key_message(exc, err, prefix, model)
    if kind in ("int_type", "int_from_float", "int_parsing"):
        msg = "must be a whole number (written without quotes or a decimal point)"
    if not loc or msg.startswith(f"{loc}."):  # a rule on several keys, or a nested one: named
        return msg
    return f"{loc} = {show(err.get('input'))}: {msg}"


def _closest(name: str, candidates: list[str]) -> list[str]:
    """The candidate most like ``name`` (case aside), if any is alike enough for a guess."""
    by_lower = {c.lower(): c for c in candidates}
    return [by_lower[c] for c in difflib.get_close_matches(name.lower(), list(by_lower), n=1, cutoff=0.6)]


def _fields_at(model: type[BaseModel] | None, path: tuple[Any, ...]) -> list[str]:
    """The field names of the sub-model of ``model`` at ``path`` (keys of nested mappings)."""
    for part in path:
        if model is None or str(part) not in model.model_fields:
            return []
        annotation = model.model_fields[str(part)].annotation
        candidates = [annotation, *typing.get_args(annotation)]
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
    return list(model.model_fields) if model is not None else []


def _key_message(exc: ValidationError, err: Any, prefix: str, model: type[BaseModel] | None) -> str:
    """``missing required key 'material'; the key 'materail' is unknown: did you mean 'material'?``"""
    loc = tuple(err["loc"])
    name, parent = str(loc[-1]), loc[:-1]
    others = exc.errors(include_url=False)
    unknown = [
        str(e["loc"][-1]) for e in others if e["type"] == "extra_forbidden" and tuple(e["loc"][:-1]) == parent
    ]
    missing = [str(e["loc"][-1]) for e in others if e["type"] == "missing" and tuple(e["loc"][:-1]) == parent]
    dotted = prefix + ".".join(str(p) for p in loc)
    at = prefix + "".join(f"{p}." for p in parent)
    if err["type"] == "missing":
        close = _closest(name, unknown)
        hint = f"; the key '{at}{close[0]}' is unknown: did you mean '{dotted}'?" if close else ""
        return f"missing required key '{dotted}'{hint}"
    known = missing + [k for k in _fields_at(model, parent) if k not in missing]
    close = _closest(name, known)
    hint = f"did you mean '{at}{close[0]}'? " if close else ""
    return f"unknown key {show(dotted)} ({hint}check the spelling; see the README's design-file reference)"
