"""Mold process profiles: data files in the top-level ``molds/`` folder, one YAML per process."""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

import yaml

PROFILE_DIR_ENV = "SPONGE_FAB_MOLDS"


def profile_dir() -> Path:
    """The folder of process profiles: ``$SPONGE_FAB_MOLDS`` or the project's ``molds/``."""
    env = os.environ.get(PROFILE_DIR_ENV)
    return Path(env) if env else Path(__file__).resolve().parents[1] / "molds"


def profile_names() -> list[str]:
    """Names of the available process profiles (file stems)."""
    return sorted(p.stem for p in profile_dir().glob("*.yaml"))


@cache
def load_profile(name: str) -> dict:
    """The profile called ``name`` as a mapping (lengths in mm, angles in degrees)."""
    path = profile_dir() / f"{name}.yaml"
    if not path.is_file():
        raise KeyError(name)
    return yaml.safe_load(path.read_text())
