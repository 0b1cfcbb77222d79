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
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sponge_fab.errors import DesignError

PROFILE_DIR_ENV = "SPONGE_FAB_MOLDS"

Positive = Field(gt=0)


class ProcessProfile(BaseModel):
    """How one printing process makes molds (all lengths mm, angles degrees); see README
    "Casting molds" for what each key does."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    label: str
    clearance_mm: float = Field(ge=0)
    min_wall_mm: float = Positive
    min_feature_mm: float = Positive
    min_cast_wall_mm: float = Positive
    draft_deg: float = Field(ge=0, lt=45)
    pin_draft_deg: float = Field(0.0, ge=0, lt=45)
    key_diameter_mm: float = Positive
    key_height_mm: float = Positive
    vent_diameter_mm: float = Positive
    pour_diameter_mm: float = Positive
    pour_taper_deg: float = Field(ge=0, lt=45)
    bolt_diameter_mm: float = Positive
    layer_height_mm: float = Positive
    bed_mm: tuple[float, float, float]
    socket_depth_mm: float = Field(2.0, gt=0)
    align_depth_mm: float = Field(6.0, gt=0)
    bond_layer_mm: float = Field(0.3, gt=0)
    waste_margin: float = Field(0.15, ge=0, lt=1)
    min_batch_g: float = Field(5.0, ge=0)
    # What the slicer is told for a mold part (3MF print settings; README "3MF print settings"):
    perimeters: int = Field(3, ge=1)
    infill_percent: int = Field(20, ge=0, le=100)

    def thin_walls(self, walls_mm: dict[str, float]) -> dict[str, float]:
        """The walls of ``walls_mm`` (name -> thickness in mm) thinner than ``min_cast_wall_mm``:
        the one thin-wall rule (casting checks and the build's warning use it)."""
        return {k: v for k, v in walls_mm.items() if v < self.min_cast_wall_mm}


def _bundled() -> dict[str, Any]:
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
    src = sources[name]
    try:
        return ProcessProfile.model_validate(yaml.safe_load(src.read_text()))
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(p) for p in err["loc"])
        raise DesignError(f"process profile {src.name}: {key} = {err.get('input')!r}: {err['msg']}") from None
