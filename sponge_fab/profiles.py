"""Mold process profiles: data files in the package (``sponge_fab/molds/*.yaml``, one per process),
read through :mod:`importlib.resources` into a frozen, validated :class:`ProcessProfile`.

``$SPONGE_FAB_MOLDS`` names an extra folder of profiles (a user's own printer); a profile there
overrides a bundled one of the same name. Every key of a profile file is a field below: an unknown
key or a missing one is refused with the file, the key and the rule.
"""

from __future__ import annotations

import os
from functools import cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from sponge_fab.errors import DesignError

if TYPE_CHECKING:
    from sponge_fab.profile_model import ProcessProfile

PROFILE_DIR_ENV = "SPONGE_FAB_MOLDS"


@cache
def _bundled() -> dict[str, Any]:  # the package's files do not change while it runs
    folder = resources.files("sponge_fab") / "molds"
    return {p.name[:-5]: p for p in folder.iterdir() if p.name.endswith(".yaml")}


def _sources() -> dict[str, Any]:
    found = _bundled()
    env = os.environ.get(PROFILE_DIR_ENV)
    if env:
        found.update({p.stem: p for p in Path(env).glob("*.yaml")})
    return found


def profile_names() -> list[str]:
    """Names of the available process profiles (file stems)."""
    return sorted(_sources())


@cache
def load_profile(name: str) -> ProcessProfile:
    """The profile called ``name``. Raises :class:`DesignError` for an unknown name or an invalid
    file (naming the file, the key and the rule)."""
    sources = _sources()
    if name not in sources:
        raise DesignError(f"process {name!r}: unknown; known: {', '.join(sorted(sources)) or 'none'}")
    from pydantic import ValidationError

    from sponge_fab.profile_model import ProcessProfile

    src = sources[name]
    try:
        return ProcessProfile.model_validate(yaml.safe_load(src.read_text()))
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(p) for p in err["loc"])
        raise DesignError(f"process profile {src.name}: {key} = {err.get('input')!r}: {err['msg']}") from None


def __getattr__(name: str) -> Any:
    if name == "ProcessProfile":  # the model, imported on first use (it needs pydantic)
        from sponge_fab.profile_model import ProcessProfile

        return ProcessProfile
    raise AttributeError(f"module 'sponge_fab.profiles' has no attribute {name!r}")
