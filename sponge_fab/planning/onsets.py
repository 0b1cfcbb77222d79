"""Predicted grasp / pinch pressures: the contact onsets of a nonlinear inflation.

``sponge-fab inflate DESIGN.yaml -o OUT`` on a design with ``actuation.object_diameter`` writes
each cell's contact onset into ``OUT/inflate.json`` (:mod:`sponge_fab.solve.pores`). The planners
(``predict``'s pressure windows, ``schedule``) take that file with ``--onsets OUT/inflate.json``
and use the onsets where the design gives no measured ``grasp`` (a measured value still wins).

The file must belong to the design: it records the design's key (:meth:`Design.inflation_key`, a hash of
everything the path depends on: geometry, walls, material, objects), and a file made for another
design is refused. A periodic-cell run is refused too: its four pores stand for an infinite
uniform array, not for the cells of a design whose walls differ.

An onset is read with a margin, as an analytical pcr is: the largest error of the nonlinear path's
pcr against the published measured pcr (``sponge_fab/data/nonlinear_validation.yaml``). It is an
onset (the pore reaches the object), not a holding force, and the planners label it
"predicted (nonlinear FE)".
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

import yaml

from sponge_fab.design import Design
from sponge_fab.errors import DesignError, StageError

PREDICTED = "predicted (nonlinear FE contact onset)"
VALIDATION = "data/nonlinear_validation.yaml"


@dataclass(frozen=True)
class OnsetMargin:
    """Relative half-width of the band around a predicted onset, and where it comes from."""

    rel: float
    source: str


@cache
def onset_margin() -> OnsetMargin:
    """The largest |pcr_path / pcr_measured - 1| over the published samples' nonlinear runs."""
    try:
        data = yaml.safe_load((resources.files("sponge_fab") / VALIDATION).read_text())
    except OSError as exc:
        raise StageError(f"sponge_fab/{VALIDATION}: cannot read ({exc.strerror})") from None
    errors = [(s["id"], s["pcr_path_kpa"] / s["pcr_measured_kpa"] - 1.0) for s in data["samples"]]
    rel = max(abs(e) for _, e in errors)
    errs = ", ".join(f"{sid} {100 * e:+.1f} %" for sid, e in errors)
    return OnsetMargin(
        rel, f"largest error of the nonlinear path's pcr against the measured pcr ({errs}; {data['run']})"
    )


def load_onsets(path: Path, design: Design) -> dict[tuple[int, int], float]:
    """The contact onsets (kPa) by cell from an ``inflate.json``; raises :class:`DesignError`
    (one line) when the file is unreadable, belongs to another design or a periodic cell, or a
    cell's pore does not reach its object on the path."""
    where = f"--onsets {path}"
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise DesignError(f"{where}: cannot read it ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise DesignError(f"{where}: not a JSON file ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, dict) or "cells" not in data or "design_key" not in data:
        raise DesignError(f"{where}: not the inflate.json of 'sponge-fab inflate' (no design_key / cells)")
    if str(data.get("supports", "")).startswith("periodic"):
        raise DesignError(
            f"{where}: a periodic-cell inflation stands for an infinite uniform array; run "
            "'sponge-fab inflate' without --periodic for this design's cells"
        )
    if data["design_key"] != design.inflation_key():
        raise DesignError(
            f"{where}: made for another design ({data.get('design')!r}, key {data['design_key']}); "
            f"{design.name!r} has key {design.inflation_key()}: inflate this design again"
        )
    out: dict[tuple[int, int], float] = {}
    for c in data["cells"]:
        if c.get("object_diameter_mm") is None:
            continue
        if c.get("contact_kpa") is None:
            raise DesignError(
                f"{where}: the pore of cell ({c['row']},{c['col']}) does not reach its "
                f"{c['object_diameter_mm']:g} mm object on that path; inflate further (--to-volume)"
            )
        out[(int(c["row"]), int(c["col"]))] = float(c["contact_kpa"])
    if not out:
        raise DesignError(f"{where}: holds no contact onsets (the design gives no actuation.object_diameter)")
    return out
