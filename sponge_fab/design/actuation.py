"""What the designer measured on a cast device: grasp (or pinch) pressures and tube flow rates.

The analytical model predicts when a cell buckles (pcr). How far above pcr a buckled cell grips an
object, or pinches a tube shut, depends on the object and is not modelled; until a post-buckling
model exists these pressures come from the user, either measured per cell (``grasp``) or as one
ratio to the predicted pcr (``grasp_ratio``). The planners always label them as user-supplied.

``grasp``, ``flow`` and ``object_diameter`` take the same forms as ``h`` (one number, ``{rows: [...]}``,
``{cols: [...]}`` or a rows x cols matrix); the design expands them to full matrices using
:data:`ACTUATION_CELL_FIELDS`. Units inside: grasp in MPa (default input unit kPa), flow in mL/s.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from sponge_fab.units import parse_quantity

FLOW_TO_ML_S = {"ml/s": 1.0, "ml/min": 1.0 / 60.0, "l/min": 1000.0 / 60.0, "ul/s": 1e-3}
_FLOW = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/]*)\s*$")


def parse_grasp(value: Any) -> float:
    """One grasp/pinch pressure in MPa (bare numbers are kPa); it must be positive."""
    p = parse_quantity(value, "pressure", "kPa")
    if p <= 0:
        raise ValueError(f"{p * 1000:g} kPa: a grasp pressure must be positive")
    return p


def parse_flow(value: Any) -> float:
    """One tube flow rate in mL/s (bare numbers are mL/s); 0 means the cell carries no tube."""
    if isinstance(value, bool):
        raise ValueError(f"expected a flow rate such as '2.5 mL/s', got {value!r}")
    if isinstance(value, int | float):
        q = float(value)
    else:
        match = _FLOW.match(value) if isinstance(value, str) else None
        if not match:
            raise ValueError(f"expected a flow rate such as '2.5 mL/s', got {value!r}")
        unit = (match.group(2) or "ml/s").lower()
        if unit not in FLOW_TO_ML_S:
            raise ValueError(f"unknown flow unit {match.group(2)!r}; use one of mL/s, mL/min, L/min, uL/s")
        q = float(match.group(1)) * FLOW_TO_ML_S[unit]
    if q < 0:
        raise ValueError(f"{q:g} mL/s: a flow rate cannot be negative")
    return q


def parse_object_diameter(value: Any) -> float:
    """Diameter (mm) of the object held in a cell's pore (a test tube, tubing OD); 0 = none."""
    d = parse_quantity(value, "length", "mm")
    if d < 0:
        raise ValueError(f"{d:g} mm: an object diameter cannot be negative")
    return d


# Keys of ``actuation`` given per cell, with the parser of one entry (used by ``Design``).
ACTUATION_CELL_FIELDS: dict[str, Callable[[Any], float]] = {
    "grasp": parse_grasp,
    "flow": parse_flow,
    "object_diameter": parse_object_diameter,
}

Matrix = tuple[tuple[float, ...], ...]


class Actuation(BaseModel):
    """User-supplied actuation data of a design (all optional).

    ``grasp``: measured grasp/pinch pressure of each cell (MPa); ``grasp_ratio``: grasp pressure
    as a multiple of the predicted pcr (> 1); ``flow``: flow rate of the tube through each cell
    (mL/s); ``object_diameter``: diameter of the object in each cell's pore (mm, 0 = none), for
    the contact onsets of ``sponge-fab inflate``; ``source``: where the numbers come from (shown
    next to them).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    grasp: Matrix | None = None
    grasp_ratio: float | None = Field(default=None, gt=1.0)
    flow: Matrix | None = None
    object_diameter: Matrix | None = None
    source: str = ""

    @field_validator("grasp_ratio")
    @classmethod
    def _one_grasp_source(cls, v: float | None, info: ValidationInfo) -> float | None:
        if v is not None and info.data.get("grasp") is not None:
            raise ValueError("give either actuation.grasp (measured) or actuation.grasp_ratio, not both")
        return v

    def grasp_kpa(self, row: int, col: int) -> float | None:
        """Measured grasp pressure of cell (row, col) in kPa, or None when not given."""
        return None if self.grasp is None else self.grasp[row][col] * 1000.0

    def object_mm(self, row: int, col: int) -> float | None:
        """Diameter (mm) of the object in cell (row, col)'s pore; None when not given or 0."""
        return None if self.object_diameter is None else (self.object_diameter[row][col] or None)

    def flow_ml_s(self, row: int, col: int) -> float | None:
        """Flow rate (mL/s) of the tube through cell (row, col), or None when not given."""
        return None if self.flow is None else self.flow[row][col]
