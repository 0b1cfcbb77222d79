"""Unit handling at the edges. Internally: mm, N, MPa. Users see pressures in kPa.

A design value may be a bare number (taken in the key's default unit) or a string with a
unit such as ``"1.5 mm"``, ``"0.06 in"``, ``"0.8 kPa"`` or ``"0.234 MPa"``.
"""

from __future__ import annotations

import math
import re

LENGTH_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "um": 1e-3, "in": 25.4, "inch": 25.4}
PRESSURE_TO_MPA = {
    "mpa": 1.0,
    "kpa": 1e-3,
    "pa": 1e-6,
    "gpa": 1e3,
    "psi": 6.894757e-3,
    "bar": 0.1,
    "mbar": 1e-4,
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z]*)\s*$")

KPA_PER_MPA = 1000.0


def kpa_to_mpa(p_kpa: float) -> float:
    """Convert a pressure from kPa (user unit) to MPa (internal unit)."""
    return p_kpa / KPA_PER_MPA


def mpa_to_kpa(p_mpa: float) -> float:
    """Convert a pressure from MPa (internal unit) to kPa (user unit)."""
    return p_mpa * KPA_PER_MPA


def parse_quantity(value: object, kind: str, default_unit: str) -> float:
    """Return ``value`` in internal units (mm for lengths, MPa for pressures).

    ``kind`` is ``"length"`` or ``"pressure"``; a bare number is in ``default_unit``.
    Raises ``ValueError`` with the accepted units when the unit is unknown.
    """
    table = LENGTH_TO_MM if kind == "length" else PRESSURE_TO_MPA
    expected = f"expected a number or a {kind} such as '1.5 {default_unit}'"
    if isinstance(value, bool):
        raise ValueError(f"{expected}, got {value!r}")
    if isinstance(value, int | float):
        return _finite(value, 1.0) * table[default_unit.lower()]
    if isinstance(value, str):
        match = _QUANTITY.match(value[:100])
        if match:
            unit = (match.group(2) or default_unit).lower()
            if unit in table:
                return _finite(float(match.group(1)), table[unit])
            raise ValueError(f"unknown {kind} unit {match.group(2)!r}; use one of {', '.join(sorted(table))}")
    raise ValueError(f"{expected}, got {'a text' if isinstance(value, str) else type(value).__name__}")


def _finite(number: float, scale: float) -> float:
    """``number * scale`` as a float; refuses NaN, infinities and numbers too large for a float."""
    try:
        out = float(number) * scale
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise ValueError("must be a finite number (not NaN, infinity, or beyond 1e308)")
    return out
