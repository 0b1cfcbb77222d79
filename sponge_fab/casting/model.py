"""What the casting stage returns: mold parts (solids in cast pose), pours, and the mold set."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import manifold3d as mf
import numpy as np

from sponge_fab.profiles import ProcessProfile

Vec3 = tuple[float, float, float]
MOLD_ROLE = "mold"


@dataclass(frozen=True)
class MoldPart:
    """One printed mold part.

    ``solid`` is the part in cast pose, in body coordinates (mm); ``pull`` the unit direction
    (body coordinates) in which it leaves the cast; ``order`` its place in the demolding sequence
    of its pour (0 comes off first); ``print_transform`` the 4x4 rigid map from cast pose to print
    pose (flat on the bed, minimum corner at the origin).
    """

    name: str
    pour: str
    solid: mf.Manifold
    pull: Vec3
    order: int
    print_transform: np.ndarray
    description: str

    @property
    def cast_transform(self) -> np.ndarray:
        """The 4x4 map from print pose back to cast pose (body coordinates)."""
        return np.linalg.inv(self.print_transform)

    def print_solid(self) -> mf.Manifold:
        """The part in print pose (mm)."""
        return self.solid.transform(self.print_transform[:3, :])

    def print_size_mm(self) -> Vec3:
        """Size (x, y, z) of the part on the bed (mm)."""
        box = self.print_solid().bounding_box()
        return (box[3] - box[0], box[4] - box[1], box[5] - box[2])


@dataclass(frozen=True)
class Pour:
    """One pour of elastomer: the body region it forms, the solid it casts (body coordinates),
    the closed-form volume of that region of the body, the spout and vent channels that fill
    beyond it (``sprues``, body coordinates), and which way is up while it cures."""

    name: str
    region: str
    cast: mf.Manifold | None
    nominal_volume_mm3: float
    sprues: mf.Manifold | None
    up: Vec3
    present: tuple[str, ...] = ()  # earlier pours that sit in the mold during this one
    mold: str = ""  # the pour whose mold parts hold this one ("" = its own)

    @property
    def sprue_mm3(self) -> float:
        """Elastomer (mm^3) that fills the spout and vents beyond the pour's region."""
        return 0.0 if self.sprues is None else self.sprues.volume()

    @property
    def mold_of(self) -> str:
        """Name of the pour whose mold parts are used for this pour."""
        return self.mold or self.name


@dataclass(frozen=True)
class MoldSet:
    """The molds of a design for one strategy and process profile: parts, pours, and the layout
    numbers the steps and checks refer to (``info``)."""

    strategy: str
    profile: ProcessProfile
    parts: tuple[MoldPart, ...]
    pours: tuple[Pour, ...]
    info: dict[str, Any] = field(default_factory=dict)

    def pour(self, name: str) -> Pour:
        """The pour called ``name``."""
        return next(p for p in self.pours if p.name == name)

    def parts_of(self, pour: str) -> list[MoldPart]:
        """The parts of one pour, in demolding order."""
        return sorted((p for p in self.parts if p.pour == pour), key=lambda p: p.order)
