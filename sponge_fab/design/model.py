"""The design: one validated, immutable value parsed once from YAML.

Conventions (see ``docs/conventions.md``):

* the cell array covers ``cols*d`` (x) by ``rows*d`` (y); cell (row i, col j) is centred at
  ``x = (j + 1/2) d``, ``y = (i + 1/2) d``; row 0 / col 0 is the corner at the origin;
* the side walls (thickness ``a``) stand outside the array, the plates (thickness ``t``) close it
  at ``z = 0 .. t`` and ``z = t + L .. L + 2t``;
* every length is in mm, every modulus and pressure in MPa inside the code.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from sponge_fab.design.actuation import ACTUATION_CELL_FIELDS, Actuation
from sponge_fab.design.materials import Material, material_cards
from sponge_fab.profiles import profile_names
from sponge_fab.units import parse_quantity

ShellModel = Literal["donnell", "sanders"]
DEFAULT_MODEL: ShellModel = "donnell"  # closest to the measured pcr and lobe counts
Side = Literal["-x", "+x", "-y", "+y"]

# Thin-shell theory is trusted up to this h/R; beyond it the design is built but warned about.
THIN_SHELL_MAX_H_OVER_R = 0.3
# Smallest ligament (mm) of elastomer left between the bore and a plate.
INLET_MARGIN_MM = 0.5
# Below this L/R a cell is a ring rather than a cylinder: the shell model finds no buckling mode
# (it fails near L/R = 0.15), so such a design is refused.
MIN_L_OVER_R = 0.25
# Every size (d, R, L, t, a, h, inlet.tube_od) lies in this range (mm): a mold is printed and cast
# to a tenth of a millimetre or so, and no printer bed reaches a metre.
SIZE_RANGE_MM = (0.01, 1000.0)
E_RANGE_MPA = (1e-4, 1e4)  # 0.1 kPa to 10 GPa: from the softest gel to a stiff plastic
DENSITY_RANGE = (0.1, 25.0)  # g/cm^3
DESCRIPTION_MAX_CHARS = 2000
# The design name is the stem of every file written and of the default output folder.
NAME_MAX_CHARS = 100
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*")


def _length(value: Any) -> float:
    return parse_quantity(value, "length", "mm")


def _pressure(value: Any) -> float:
    return parse_quantity(value, "pressure", "kPa")


def size_mm(value: Any) -> float:
    """A size (mm) that something can be made at: within :data:`SIZE_RANGE_MM`."""
    mm = _length(value)
    lo, hi = SIZE_RANGE_MM
    if mm <= 0:
        raise ValueError(f"{mm:g} mm: must be positive")
    if not lo <= mm <= hi:
        raise ValueError(f"{mm:g} mm: outside the range {lo:g} to {hi:g} mm that can be made and cast")
    return mm


def _position_mm(value: Any) -> float:
    mm = _length(value)
    if abs(mm) > SIZE_RANGE_MM[1]:
        raise ValueError(f"{mm:g} mm: beyond +-{SIZE_RANGE_MM[1]:g} mm")
    return mm


def check_text(value: Any, max_chars: int) -> str:
    """``value`` if it is a text of at most ``max_chars`` characters without control characters
    (tab and newline allowed): it is written into STEP headers, 3MF XML and the report."""
    if not isinstance(value, str):
        raise ValueError("must be a text")
    if len(value) > max_chars:
        raise ValueError(f"is {len(value)} characters long; at most {max_chars}")
    bad = next((c for c in value if unicodedata.category(c) in ("Cc", "Cs") and c not in "\t\n"), None)
    if bad is not None:
        raise ValueError(f"contains the control character U+{ord(bad):04X}; only tab and newline are allowed")
    return value


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class MaterialSpec(_Frozen):
    """Explicit elastic constants. ``E`` is a pressure (default unit kPa), ``density`` g/cm^3."""

    E: float
    nu: float = Field(gt=-1.0, lt=0.5)
    density: float = Field(default=1.05, ge=DENSITY_RANGE[0], le=DENSITY_RANGE[1])
    name: str = "custom"

    @field_validator("E", mode="before")
    @classmethod
    def _e_units(cls, v: Any) -> float:
        mpa = _pressure(v)
        lo, hi = E_RANGE_MPA
        if not lo <= mpa <= hi:  # said in kPa, the user's unit (the input is quoted beside it)
            raise ValueError(f"{mpa * 1e3:g} kPa: Young's modulus must be {lo * 1e3:g} to {hi * 1e3:g} kPa")
        return mpa

    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, v: Any) -> str:
        return check_text(v, NAME_MAX_CHARS)


class Inlet(_Frozen):
    """The pneumatic inlet: a bore through one side wall, with a boss and a barb for the tube.

    ``side`` names the wall by its outward normal; ``offset`` (mm) runs along the wall from its
    centre (towards +x or +y); ``z`` (mm) is the bore axis height from the cavity mid-height.
    """

    side: Side = "-x"
    offset: float = 0.0
    z: float = 0.0
    tube_od: float = Field(default=4.0, gt=0)
    fitting: Literal["barb", "push-fit"] = "barb"

    @field_validator("offset", "z", mode="before")
    @classmethod
    def _units(cls, v: Any) -> float:
        return _position_mm(v)

    @field_validator("tube_od", mode="before")
    @classmethod
    def _size(cls, v: Any) -> float:
        return size_mm(v)

    @property
    def bore_d(self) -> float:
        """Diameter (mm) of the bore through the wall: half the tube OD, as for a barb's bore."""
        return 0.5 * self.tube_od

    @property
    def boss_d(self) -> float:
        """Outer diameter (mm) of the boss that carries the barb or socket."""
        return self.tube_od + 4.0

    @property
    def boss_length(self) -> float:
        """How far (mm) the boss and barb stand out from the side wall."""
        return 2.5 * self.tube_od


class Design(_Frozen):
    """A validated SPoNGe design. Lengths in mm, moduli in MPa; ``h`` is a rows x cols matrix."""

    name: str
    material: Material
    rows: int = Field(ge=1, le=64, strict=True)
    cols: int = Field(ge=1, le=64, strict=True)
    d: float = Field(gt=0)
    R: float = Field(gt=0)
    L: float = Field(gt=0)
    t: float = Field(gt=0)
    a: float = Field(gt=0)
    h: tuple[tuple[float, ...], ...]
    inlet: Inlet = Inlet()
    process: str = "fdm-0.4"
    model: ShellModel = DEFAULT_MODEL
    description: str = ""
    actuation: Actuation | None = None

    # -- parsing ---------------------------------------------------------------------------
    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, v: Any) -> str:
        return check_name(v)

    @field_validator("d", "R", "L", "t", "a", mode="before")
    @classmethod
    def _lengths(cls, v: Any) -> float:
        return size_mm(v)

    @field_validator("description", mode="before")
    @classmethod
    def _description(cls, v: Any) -> str:
        return check_text(v, DESCRIPTION_MAX_CHARS)

    @field_validator("process")
    @classmethod
    def _process(cls, v: str) -> str:
        known = profile_names()
        if v not in known:
            raise ValueError(f"unknown mold process profile; known: {', '.join(known) or 'none'}")
        return v

    @field_validator("material", mode="before")
    @classmethod
    def _material(cls, v: Any) -> Any:
        if isinstance(v, Material):
            return v
        if isinstance(v, str):
            cards = material_cards()
            if v not in cards:
                raise ValueError(f"unknown material card {v!r}; known: {', '.join(sorted(cards))}")
            return cards[v]
        if isinstance(v, dict) and "E_mpa" in v:  # a dumped Material (see Design.replace)
            return Material(**v)
        if isinstance(v, dict):
            from sponge_fab.design.load import format_validation_error

            try:
                spec = MaterialSpec.model_validate(v)
            except ValidationError as exc:  # one line, as every message (not pydantic's report)
                raise ValueError(format_validation_error(exc, prefix="material.")) from None
            return Material(name=spec.name, E_mpa=spec.E, nu=spec.nu, density_g_cm3=spec.density)
        raise ValueError("must be a card name or a mapping with E, nu (and density)")

    @model_validator(mode="before")
    @classmethod
    def _expand_h(cls, data: Any) -> Any:
        rows, cols = (data.get("rows"), data.get("cols")) if isinstance(data, dict) else (0, 0)
        if _positive_int(rows) and _positive_int(cols) and "h" in data:
            data = dict(data)
            data["h"] = expand_cell_field(data["h"], data.get("rows"), data.get("cols"), "h", size_mm)
        if _positive_int(rows) and _positive_int(cols) and isinstance(data.get("actuation"), dict):
            act = dict(data["actuation"])
            for key, parse in ACTUATION_CELL_FIELDS.items():
                if act.get(key) is not None:
                    act[key] = expand_cell_field(act[key], rows, cols, f"actuation.{key}", parse)
            data = {**data, "actuation": act}
        return data

    # -- rules that involve several keys --------------------------------------------------
    @model_validator(mode="after")
    def _buildable(self) -> Design:
        if self.L < MIN_L_OVER_R * self.R:
            raise ValueError(
                f"L = {self.L:g} mm: the cylinders are too short to buckle as shells; need "
                f"L >= {MIN_L_OVER_R:g} R = {MIN_L_OVER_R * self.R:g} mm"
            )
        for i, row in enumerate(self.h):
            for j, h in enumerate(row):
                where = f"h[{i}][{j}]" if self.rows * self.cols > 1 else "h"
                if h <= 0:
                    raise ValueError(f"{where} = {h:g} mm: wall thickness must be positive")
                if h >= self.R:
                    raise ValueError(
                        f"{where} = {h:g} mm: wall must be thinner than the radius R = {self.R:g} mm"
                    )
                if 2 * self.R + h >= self.d:
                    raise ValueError(
                        f"{where} = {h:g} mm: neighbouring pores overlap, 2R + h = "
                        f"{2 * self.R + h:g} mm must be < d = {self.d:g} mm"
                    )
        self._check_inlet()
        self._check_objects()
        return self

    def _check_objects(self) -> None:
        sizes = self.actuation.object_diameter if self.actuation else None
        for i, row in enumerate(sizes or ()):
            for j, size in enumerate(row):
                pore = 2 * self.R - self.h[i][j]
                if size >= pore:
                    where = (
                        f"actuation.object_diameter[{i}][{j}]"
                        if self.rows * self.cols > 1
                        else "actuation.object_diameter"
                    )
                    raise ValueError(
                        f"{where} = {size:g} mm: the object must fit the pore at rest, diameter "
                        f"2R - h = {pore:g} mm"
                    )

    def _check_inlet(self) -> None:
        inlet = self.inlet
        half_bore = inlet.bore_d / 2
        if abs(inlet.z) + half_bore + INLET_MARGIN_MM > self.L / 2:
            raise ValueError(
                f"inlet.z = {inlet.z:g} mm: the bore (diameter {inlet.bore_d:g} mm) would cut a "
                f"plate; need |z| + {half_bore + INLET_MARGIN_MM:g} mm <= L/2 = {self.L / 2:g} mm"
            )
        half_boss = inlet.boss_d / 2
        if abs(inlet.z) + half_boss > self.L / 2 + self.t:
            raise ValueError(
                f"inlet.tube_od = {inlet.tube_od:g} mm: the boss (diameter {inlet.boss_d:g} mm) "
                f"does not fit on the side wall of height L + 2t = {self.L + 2 * self.t:g} mm"
            )
        wall_len = self.cols * self.d if inlet.side in ("-y", "+y") else self.rows * self.d
        if abs(inlet.offset) + half_boss > wall_len / 2:
            raise ValueError(
                f"inlet.offset = {inlet.offset:g} mm: the boss (diameter {inlet.boss_d:g} mm) "
                f"runs off the {inlet.side} wall; need |offset| <= {wall_len / 2 - half_boss:g} mm"
            )

    def inflation_key(self) -> str:
        """16 hex digits of a hash of what a nonlinear inflation of this design depends on: the
        design without its name, description and measured actuation data (the object diameters
        stay in). ``inflate.json`` records it; the planners' ``--onsets`` checks it."""
        data = self.model_dump(mode="json")
        for key in ("name", "description"):
            data.pop(key, None)
        act = data.get("actuation") or {}
        data["actuation"] = {"object_diameter": act.get("object_diameter")}
        text = json.dumps(data, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def replace(self, **changes: Any) -> Design:
        """A validated copy with ``changes`` applied (same forms as in a design file).

        Raises :class:`~sponge_fab.errors.DesignError` when the result is not buildable.
        """
        from sponge_fab.design.load import design_from_dict

        data = self.model_dump()
        grasp = (data.get("actuation") or {}).get("grasp")
        if grasp is not None:  # held in MPa; a bare number in a design file is kPa
            data["actuation"]["grasp"] = [[f"{v!r} MPa" for v in row] for row in grasp]
        return design_from_dict({**data, **changes}, source=self.name)

    # -- derived quantities ---------------------------------------------------------------
    @property
    def cells(self) -> list[Cell]:
        """All cells, row by row, with their centres (mm) and wall thickness (mm)."""
        return [
            Cell(i, j, (j + 0.5) * self.d, (i + 0.5) * self.d, self.h[i][j])
            for i in range(self.rows)
            for j in range(self.cols)
        ]

    @property
    def outer_size(self) -> tuple[float, float, float]:
        """Outer size (x, y, z) in mm of the walled block, without the inlet boss."""
        return (self.cols * self.d + 2 * self.a, self.rows * self.d + 2 * self.a, self.L + 2 * self.t)

    @property
    def porosity(self) -> float:
        """Phi = pi R^2 / d^2, as the paper defines it."""
        return math.pi * self.R**2 / self.d**2

    def warnings(self) -> list[str]:
        """Non-fatal remarks: where the thin-shell model is outside its validated range."""
        out = []
        worst = max(max(row) for row in self.h)
        if worst / self.R > THIN_SHELL_MAX_H_OVER_R:
            out.append(
                f"h/R = {worst / self.R:.2f} exceeds {THIN_SHELL_MAX_H_OVER_R}: thin-shell "
                "predictions are less reliable (trust the FE result)"
            )
        return out


@dataclass(frozen=True)
class Cell:
    """One unit cell: lattice position, centre (mm) and wall thickness (mm)."""

    row: int
    col: int
    x: float
    y: float
    h: float


def check_name(value: Any) -> str:
    """``value`` if it is a safe file-name stem (the default output folder and every file name
    derive from it): 1 to :data:`NAME_MAX_CHARS` letters, digits, ``_ . -``, starting with a letter,
    digit or ``_`` (so never ``.``, ``..``, a hidden or option-like name, a path or a control
    character). Raises ``ValueError`` naming the rule."""
    if not isinstance(value, str):
        raise ValueError("must be a text (a file-name stem)")
    if len(value) > NAME_MAX_CHARS:
        raise ValueError(f"is {len(value)} characters long; at most {NAME_MAX_CHARS} (it names files)")
    if not NAME_PATTERN.fullmatch(value):
        raise ValueError(
            "must be a file-name stem: letters, digits, '_', '.', '-', starting with a letter, digit "
            "or '_' (no path separators, no leading dot, no spaces or control characters)"
        )
    return value


def _positive_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1


def expand_cell_field(
    value: Any, rows: Any, cols: Any, key: str, parse: Callable[[Any], float] = _length
) -> tuple[tuple[float, ...], ...]:
    """Expand a per-cell quantity given as a number, ``{rows: [...]}``, ``{cols: [...]}`` or a
    rows x cols matrix into a full matrix. ``parse`` turns one entry into internal units (default:
    a length in mm). Raises ``ValueError`` naming the rule broken.
    """
    if isinstance(value, dict):
        if set(value) == {"rows"}:
            per = _list(value["rows"], rows, f"{key}.rows", "rows", parse)
            return tuple(tuple(per[i] for _ in range(cols)) for i in range(rows))
        if set(value) == {"cols"}:
            per = _list(value["cols"], cols, f"{key}.cols", "cols", parse)
            return tuple(tuple(per) for _ in range(rows))
        raise ValueError(f"{key}: a mapping must have exactly one key, 'rows' or 'cols'; got {sorted(value)}")
    if isinstance(value, list | tuple):
        if value and all(isinstance(r, list | tuple) for r in value):
            if len(value) != rows:
                raise ValueError(f"{key}: matrix has {len(value)} rows, the design has rows = {rows}")
            return tuple(tuple(_list(r, cols, f"{key}[{i}]", "cols", parse)) for i, r in enumerate(value))
        raise ValueError(
            f"{key}: a flat list is ambiguous; write {{rows: [...]}}, {{cols: [...]}} or a rows x cols matrix"
        )
    try:
        single = parse(value)
    except ValueError as exc:
        raise ValueError(f"{key}: {exc}") from None
    return tuple(tuple(single for _ in range(cols)) for _ in range(rows))


def _list(values: Any, expected: int, key: str, what: str, parse: Callable[[Any], float]) -> list[float]:
    if not isinstance(values, list | tuple):
        raise ValueError(f"{key}: expected a list of {expected} values, got {values!r}")
    if len(values) != expected:
        raise ValueError(f"{key}: has {len(values)} values, the design has {what} = {expected}")
    out = []
    for k, v in enumerate(values):
        try:
            out.append(parse(v))
        except ValueError as exc:
            raise ValueError(f"{key}[{k}]: {exc}") from None
    return out
