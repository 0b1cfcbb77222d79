"""The documented Python API (README "Python API"), re-exported by :mod:`sponge_fab`:

``load_design(path) -> Design``, ``predict(design) -> list[CellPrediction]``,
``validate(design, fidelity=..., out=None) -> FEResult`` and
``build(design_or_path, out, options) -> BuildResult``.

Each function imports its stage when called, so ``import sponge_fab`` stays light (no CAD
kernel, FE solver or matplotlib until a function needs them).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable

    from sponge_fab.analytical import CellPrediction
    from sponge_fab.build import BuildOptions, BuildResult
    from sponge_fab.choices import Fidelity
    from sponge_fab.design import Design
    from sponge_fab.solve import FEResult


def load_design(path: str | Path) -> Design:
    """The validated, immutable design of a YAML file (lengths mm, pressures kPa unless a unit is
    written). Raises :class:`~sponge_fab.errors.DesignError` naming the key, value and rule."""
    from sponge_fab.design import load_design as _load

    return _load(path)


def predict(design: Design, model: str | None = None) -> list[CellPrediction]:
    """Analytical buckling of every cell, row by row: ``.pcr_kpa`` (kPa), ``.buckling.n`` (lobes),
    ``.h_mm``; ``model`` ("donnell" or "sanders") defaults to the design's."""
    from sponge_fab.analytical import predict as _predict

    return _predict(design, model)


def validate(
    design: Design, fidelity: Fidelity = "default", periodic: bool = False, out: str | Path | None = None
) -> FEResult:
    """FE buckling of the whole structure under cavity pressure (NGSolve shell model): modes with
    pcr (kPa), pattern and lobes, and per cell of mode 1. With ``out``, also writes
    ``fe_result.json``, the mode shapes (VTU, PVD) and the pictures there."""
    from sponge_fab.solve import analyse, write_outputs

    result, run = analyse(design, fidelity=fidelity, periodic=periodic)
    if out is not None:
        write_outputs(result, run, Path(out))
    return result


def build(
    design: Design | str | Path,
    out: str | Path,
    options: BuildOptions | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> BuildResult:
    """The whole pipeline (body, molds, analytical, FE, report) into the folder ``out``, written
    atomically; ``design`` is a :class:`Design` or the path of a design file."""
    from sponge_fab.build import BuildOptions
    from sponge_fab.build import build as _build

    return _build(design, Path(out), options or BuildOptions(), on_stage)


__all__ = ["build", "load_design", "predict", "validate"]
