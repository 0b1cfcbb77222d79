"""The process profile model: how one printing process makes molds (frozen, validated; loaded by
:func:`sponge_fab.profiles.load_profile`). Kept apart from the profile listing so that the command
line can list the profiles for its help without importing pydantic."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Positive = Field(gt=0)


class ToleranceEntry(BaseModel):
    """One fabrication tolerance: one standard deviation ``sd`` of a normal error (mm, or a
    fraction for ``E_rel``), drawn ``per`` cell, part or elastomer batch, and its ``source``."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    sd: float = Field(ge=0)
    per: Literal["cell", "part", "batch"]
    source: str = Field(min_length=1)


class Tolerances(BaseModel):
    """The profile's ``tolerances`` block (``sponge-fab tolerance``)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    h_mm: ToleranceEntry
    R_mm: ToleranceEntry
    L_mm: ToleranceEntry
    t_mm: ToleranceEntry
    E_rel: ToleranceEntry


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
    # Fabrication errors for the tolerance Monte Carlo (None: the profile gives none).
    tolerances: Tolerances | None = None

    def thin_walls(self, walls_mm: dict[str, float]) -> dict[str, float]:
        """The walls of ``walls_mm`` (name -> thickness in mm) thinner than ``min_cast_wall_mm``:
        the one thin-wall rule (casting checks and the build's warning use it)."""
        return {k: v for k, v in walls_mm.items() if v < self.min_cast_wall_mm}
