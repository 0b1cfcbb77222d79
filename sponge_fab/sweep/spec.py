"""The sweep SPEC: a base design, what varies, how it is sampled and which stages run.

Parsed once, at the edge, into a frozen :class:`SweepSpec`; unknown keys are refused. Example::

    base: ../templates/gripper4x2.yaml      # a design file (relative to the SPEC) or a mapping
    vary:
      L: {min: 25, max: 46, steps: 4}       # a range (steps: grid only)
      h.rows[0]: [1.2, 1.5, 1.8]            # or a list of values
      E: {min: 200 kPa, max: 260 kPa}
    sampling: {method: lhs, n: 100, seed: 1}  # grid | random | lhs
    stages: [analytical, {fe: {fidelity: coarse}}, molds-check]
    # or, slow (minutes a point): {nonlinear: {fidelity: coarse, periodic: true, imperfection: 0.01}}
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from sponge_fab.choices import IMPERFECTION_H
from sponge_fab.design.load import format_validation_error
from sponge_fab.errors import DesignError
from sponge_fab.mesh.meshing import FIDELITIES
from sponge_fab.units import parse_quantity

# Scalar design keys a sweep may vary, with their kind and default unit.
SCALAR_KEYS = {
    "L": "length",
    "R": "length",
    "d": "length",
    "t": "length",
    "a": "length",
    "h": "length",
    "E": "pressure",
}
PER_GROUP_KEY = re.compile(r"^h\.(rows|cols)\[(\d+)\]$")
STAGES = ("analytical", "fe", "molds-check", "nonlinear")
# stages that take options, as ``{name: {option: value}}`` inside ``stages``
OPTION_STAGES = ("fe", "nonlinear")


def key_kind(key: str) -> str:
    """``"length"`` or ``"pressure"`` for a variable key; raises ``ValueError`` for an unknown one."""
    if key in SCALAR_KEYS:
        return SCALAR_KEYS[key]
    if PER_GROUP_KEY.match(key):
        return "length"
    raise ValueError(f"cannot vary {key!r}; variable keys are {', '.join(SCALAR_KEYS)}, h.rows[i], h.cols[j]")


def to_user_unit(key: str, value: Any) -> float:
    """A SPEC value in the key's user unit: mm for lengths, kPa for E."""
    kind = key_kind(key)
    if kind == "length":
        return parse_quantity(value, "length", "mm")
    return parse_quantity(value, "pressure", "kPa") * 1000.0


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Range(_Frozen):
    """A closed interval ``min .. max`` (user units); ``steps`` points when sampled on a grid."""

    min: float
    max: float
    steps: int | None = Field(default=None, ge=1, le=10000)

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if not self.max >= self.min:
            raise ValueError(f"max = {self.max:g} must be >= min = {self.min:g}")
        return self


class Sampling(_Frozen):
    """``grid`` (every combination), ``random`` (uniform) or ``lhs`` (Latin hypercube), with a seed."""

    method: Literal["grid", "random", "lhs"] = "grid"
    n: int | None = Field(default=None, ge=1, le=1_000_000)
    seed: int = 0


class FEStage(_Frozen):
    fidelity: str = "coarse"

    @field_validator("fidelity")
    @classmethod
    def _fidelity(cls, v: str) -> str:
        if v not in FIDELITIES:
            raise ValueError(f"must be one of {', '.join(FIDELITIES)}")
        return v


class NonlinearStage(FEStage):
    """Options of the nonlinear inflation stage (as ``sponge-fab inflate --stop-at-pcr``): the
    solid mesh level, the 2 x 2 periodic cell instead of the walled array, and the imperfection's
    amplitude as a fraction of h (its shape: the inflation's seed, ``choices.SEED_WINDOW``)."""

    periodic: bool = False
    imperfection: float = Field(default=IMPERFECTION_H, ge=0.0, le=0.5)


class SweepSpec(_Frozen):
    """A validated SPEC. ``base`` is the base design as a mapping (as read from YAML); ``vary``
    maps each variable key to a list of values or a :class:`Range` (user units: mm, kPa)."""

    base: dict[str, Any]
    base_source: str = "inline"
    vary: dict[str, tuple[float, ...] | Range] = Field(min_length=1)
    sampling: Sampling = Sampling()
    stages: tuple[str, ...] = ("analytical",)
    fe: FEStage | None = None
    nonlinear: NonlinearStage | None = None
    max_points: int = Field(default=100_000, ge=1)

    @field_validator("vary", mode="before")
    @classmethod
    def _vary(cls, v: Any) -> Any:
        if not isinstance(v, dict):
            raise ValueError("must map each key to a list of values or {min, max[, steps]}")
        out: dict[str, Any] = {}
        for key, spec in v.items():
            key_kind(str(key))
            if isinstance(spec, list | tuple):
                if not spec:
                    raise ValueError(f"{key}: the list of values is empty")
                out[key] = tuple(to_user_unit(key, x) for x in spec)
            elif isinstance(spec, dict):
                out[key] = {k: (to_user_unit(key, x) if k in ("min", "max") else x) for k, x in spec.items()}
            else:
                out[key] = (to_user_unit(key, spec),)
        rows_cols = {m.group(1) for k in out if (m := PER_GROUP_KEY.match(k))}
        if len(rows_cols) > 1 or (rows_cols and "h" in out):
            raise ValueError("vary at most one of h, h.rows[i], h.cols[j] kinds at a time")
        return out

    @field_validator("stages", mode="before")
    @classmethod
    def _stages(cls, v: Any) -> Any:
        items = [v] if isinstance(v, str | dict) else list(v or [])
        names = []
        for item in items:
            name = next(iter(item)) if isinstance(item, dict) and len(item) == 1 else item
            if not isinstance(name, str):
                raise ValueError(f"{item!r}: a stage is a name or {{fe: {{fidelity: ...}}}}")
            if name not in STAGES:
                raise ValueError(f"unknown stage {name!r}; available: {', '.join(STAGES)}")
            if isinstance(item, dict) and name not in OPTION_STAGES:
                raise ValueError(f"stage {name!r} takes no options; only {', '.join(OPTION_STAGES)} do")
            names.append(name)
        if not names:
            raise ValueError("give at least one stage")
        return tuple(dict.fromkeys(names))

    @model_validator(mode="before")
    @classmethod
    def _stage_options(cls, data: Any) -> Any:
        """``{fe: {fidelity: coarse}}`` (or ``{nonlinear: {...}}``) inside ``stages`` becomes the
        ``fe`` (``nonlinear``) options."""
        if isinstance(data, dict):
            stages = data.get("stages")
            stages = [stages] if isinstance(stages, dict) else stages
            for item in stages if isinstance(stages, list) else []:
                if isinstance(item, dict) and len(item) == 1 and next(iter(item)) in OPTION_STAGES:
                    name = next(iter(item))
                    data = {**data, name: item[name] or {}}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> SweepSpec:
        for key, spec in self.vary.items():
            if isinstance(spec, Range) and self.sampling.method == "grid" and spec.steps is None:
                raise ValueError(f"vary.{key}: a range needs 'steps' for grid sampling")
            if isinstance(spec, Range) and self.sampling.method != "grid" and spec.steps is not None:
                raise ValueError(f"vary.{key}: 'steps' applies to grid sampling only")
        if self.sampling.method != "grid" and self.sampling.n is None:
            raise ValueError(f"sampling.n: {self.sampling.method} sampling needs the number of points n")
        if self.sampling.method == "grid" and self.sampling.n is not None:
            raise ValueError("sampling.n: a grid has every combination; n is for random or lhs")
        if "fe" in self.stages and self.fe is None:
            object.__setattr__(self, "fe", FEStage())
        if "nonlinear" in self.stages and self.nonlinear is None:
            object.__setattr__(self, "nonlinear", NonlinearStage())
        return self

    @property
    def fidelity(self) -> str | None:
        """FE mesh level when the ``fe`` stage runs, else None."""
        return self.fe.fidelity if "fe" in self.stages and self.fe else None

    @property
    def options(self) -> dict[str, Any]:
        """What the workers need besides the stages: ``fidelity`` (the ``fe`` stage's mesh level
        or None) and ``nonlinear`` (that stage's options as a mapping, or None)."""
        nl = self.nonlinear.model_dump() if "nonlinear" in self.stages and self.nonlinear else None
        return {"fidelity": self.fidelity, "nonlinear": nl}


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a SPEC file; a base design path is read relative to the SPEC's folder.

    Raises :class:`DesignError` (one line naming the key, the value and the rule).
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise DesignError(f"{path}: cannot read the sweep SPEC ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise DesignError(f"{path}: malformed YAML: {getattr(exc, 'problem', None) or exc}") from None
    if not isinstance(data, dict):
        raise DesignError(f"{path}: a sweep SPEC must be a YAML mapping")
    base = data.get("base")
    if isinstance(base, str):
        base_path = (path.parent / base).resolve()
        try:
            base_data = yaml.safe_load(base_path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise DesignError(f"{path}: base = {base!r}: cannot read the design file ({exc})") from None
        data = {**data, "base": base_data, "base_source": str(base_path)}
    return spec_from_dict(data, source=str(path))


def spec_from_dict(data: dict[str, Any], source: str = "spec") -> SweepSpec:
    """Validate a SPEC given as a mapping (``base`` already a mapping)."""
    try:
        return SweepSpec(**data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        if err["type"] == "extra_forbidden":
            loc = ".".join(str(p) for p in err["loc"])
            raise DesignError(
                f"{source}: unknown key '{loc}' (check the spelling; the SPEC keys are "
                "base, vary, sampling, stages, fe, nonlinear, max_points: docs/sweep.md)"
            ) from None
        raise DesignError(f"{source}: {format_validation_error(exc)}") from None
