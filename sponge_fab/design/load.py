"""Reading design files: YAML in, a validated :class:`Design` out, or one clear error line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from sponge_fab.design.model import Design
from sponge_fab.errors import DesignError


def load_design(path: str | Path) -> Design:
    """Parse and validate the design file at ``path``.

    Raises :class:`DesignError` (one line naming the key, the value and the rule).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise DesignError(f"{path}: cannot read design file ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise DesignError(f"{path}: malformed YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise DesignError(f"{path}: a design file must be a YAML mapping of keys to values")
    return design_from_dict(data, source=str(path))


def design_from_dict(data: dict[str, Any], source: str = "design") -> Design:
    """Validate a design given as a plain mapping (as read from YAML)."""
    try:
        return Design(**data)
    except ValidationError as exc:
        raise DesignError(f"{source}: {format_validation_error(exc)}") from None
    except TypeError as exc:  # e.g. a non-string key
        raise DesignError(f"{source}: {exc}") from None


def format_validation_error(exc: ValidationError) -> str:
    """Turn pydantic's first error into ``key = value: rule``."""
    err = exc.errors(include_url=False)[0]
    loc = ".".join(str(p) for p in err["loc"])
    msg = err["msg"].removeprefix("Value error, ")
    kind = err["type"]
    if kind == "missing":
        return f"missing required key '{loc}'"
    if kind == "extra_forbidden":
        return f"unknown key '{loc}' (check the spelling; see the README's design-file reference)"
    if not loc:  # a rule on several keys; the message names them
        return msg
    return f"{loc} = {err.get('input')!r}: {msg}"
