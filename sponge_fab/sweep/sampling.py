"""From a SPEC to design points: sample the varied keys, apply each sample to the base design.

A point's key is a hash of the design it describes (and the stages run on it), so a resumed sweep
recognises every point it has already finished, whatever order the points come in.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from pydantic import ValidationError

from sponge_fab.design import Design
from sponge_fab.design.load import design_from_dict, format_validation_error
from sponge_fab.errors import DesignError
from sponge_fab.sweep.spec import PER_GROUP_KEY, Range, SweepSpec


@dataclass(frozen=True)
class Point:
    """One design point: its index in the sweep, sampled values (user units: mm, kPa), the design
    mapping (internal units, as :meth:`Design.model_dump`), its hash, and the validated design or
    the reason it was refused (both None until :func:`validate_point` has run)."""

    index: int
    values: dict[str, float]
    raw: dict[str, Any]
    key: str
    design: Design | None
    error: str | None


def sample_values(spec: SweepSpec) -> list[dict[str, float]]:
    """The sampled values of the varied keys, one mapping per point (user units)."""
    keys = list(spec.vary)
    s = spec.sampling
    if s.method == "grid":
        axes = [_grid_axis(spec.vary[k]) for k in keys]
        return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*axes)]
    assert s.n is not None  # the SPEC requires n for random and lhs sampling
    if s.method == "random":
        u = np.random.default_rng(s.seed).random((s.n, len(keys)))
    else:
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(keys), seed=s.seed).random(s.n)
    return [{k: _from_unit(spec.vary[k], float(u[i, j])) for j, k in enumerate(keys)} for i in range(s.n)]


def _grid_axis(v: tuple[float, ...] | Range) -> list[float]:
    if isinstance(v, Range):
        assert v.steps is not None  # the SPEC requires steps for a range on a grid
        return [float(x) for x in np.linspace(v.min, v.max, v.steps)]
    return list(v)


def _from_unit(v: tuple[float, ...] | Range, u: float) -> float:
    """Map ``u`` in [0, 1) to the range (linearly) or to one of the listed values (equal shares)."""
    if isinstance(v, Range):
        return v.min + u * (v.max - v.min)
    return v[min(int(u * len(v)), len(v) - 1)]


def apply_values(base: Design, values: dict[str, float]) -> dict[str, Any]:
    """The design mapping (internal units) of ``base`` with ``values`` applied.

    ``actuation`` is dropped: no sweep stage uses it, and it belongs to the base's walls.
    Raises :class:`DesignError` for an index beyond the base's rows/cols.
    """
    raw = base.model_dump()
    raw["actuation"] = None
    h = [list(row) for row in base.h]
    for key, value in values.items():
        group = PER_GROUP_KEY.match(key)
        if key == "E":
            raw["material"] = {**raw["material"], "E_mpa": value / 1000.0}
        elif key == "h":
            h = [[value] * base.cols for _ in range(base.rows)]
        elif group:
            axis, k = group.group(1), int(group.group(2))
            size = base.rows if axis == "rows" else base.cols
            if k >= size:
                raise DesignError(f"vary.{key}: index {k} is beyond the base design's {axis} = {size}")
            for i in range(base.rows):
                for j in range(base.cols):
                    if (i if axis == "rows" else j) == k:
                        h[i][j] = value
        else:
            raw[key] = value
    raw["h"] = tuple(tuple(row) for row in h)
    return raw


def point_key(raw: dict[str, Any], stages: tuple[str, ...], options: dict[str, Any]) -> str:
    """Hash (16 hex digits) of a point's design and of what is computed on it (``options``: see
    :attr:`SweepSpec.options`; the nonlinear options enter only when that stage runs, so the keys
    of sweeps without it are what they were)."""
    what = {"design": raw, "stages": list(stages), "fidelity": options.get("fidelity")}
    if options.get("nonlinear") is not None:
        what["nonlinear"] = options["nonlinear"]
    text = json.dumps(what, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def make_points(spec: SweepSpec) -> tuple[Design, list[Point]]:
    """The base design and the sampled points, checked before any work is sent out: the base is
    validated, and points are validated in order until one is valid (the workers validate the
    others, so a 10,000-point sweep does not wait for the client to check each one).

    Raises :class:`DesignError` when the base is invalid, the SPEC asks for more than
    ``max_points`` points, or no sampled point is a valid design.
    """
    base = design_from_dict(spec.base, source=f"base ({spec.base_source})")
    samples = sample_values(spec)
    if len(samples) > spec.max_points:
        raise DesignError(
            f"the SPEC gives {len(samples)} points, more than max_points = "
            f"{spec.max_points}; raise max_points to run it"
        )
    points, found = [], False
    for i, values in enumerate(samples):
        raw = apply_values(base, values)
        p = Point(i, values, raw, point_key(raw, spec.stages, spec.options), None, None)
        if not found:  # the first valid point proves the SPEC; workers validate the rest
            p = validate_point(p)
            found = p.design is not None
        points.append(p)
    if not found:
        ranges = ", ".join(f"{k} = {_describe(v)}" for k, v in spec.vary.items())
        raise DesignError(
            f"vary: no sampled point is a valid design ({ranges}); first refusal: {points[0].error}"
        )
    return base, points


def validate_point(p: Point) -> Point:
    """``p`` with its design validated (``design`` set) or refused (``error`` set)."""
    if p.design is not None or p.error is not None:
        return p
    try:
        return replace(p, design=Design(**p.raw))
    except ValidationError as exc:
        return replace(p, error=format_validation_error(exc))


def _describe(v: tuple[float, ...] | Range) -> str:
    if isinstance(v, Range):
        return f"{v.min:g}..{v.max:g}"
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"
