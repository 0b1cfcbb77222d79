"""Element sizes per fidelity level, from the two tables in ``sponge_fab/data``: numbers only
(no mesher), so the size bound (:mod:`sponge_fab.mesh.budget`) and the option checks read them
before NGSolve is imported."""

from __future__ import annotations

from functools import cache
from importlib import resources

import yaml

from sponge_fab.design import Design
from sponge_fab.errors import StageError

# Largest cylinder element size as a multiple of the thinnest wall: P3 tets of 4 h (h = 1.5 mm) are
# converged to 0.03 %; at h = 1 mm and 6 mm tets (6 h) the solve returned a spurious 0.003 kPa mode.
MAX_ASPECT = 4.0


@cache
def fidelity_table() -> dict[str, dict]:
    """Shell mesh settings per fidelity level, from ``sponge_fab/data/fe_fidelity.yaml``."""
    text = resources.files("sponge_fab").joinpath("data/fe_fidelity.yaml").read_text()
    return yaml.safe_load(text)


@cache
def solid_fidelity_table() -> dict[str, dict]:
    """Element sizes and order per fidelity level, from ``sponge_fab/data/fe_solid_fidelity.yaml``."""
    text = resources.files("sponge_fab").joinpath("data/fe_solid_fidelity.yaml").read_text()
    return yaml.safe_load(text)


def shell_maxh(R: float, level: str) -> dict[str, float]:
    """Shell element size (mm) per region kind at a fidelity level (sizes scale with R)."""
    cfg = fidelity_table()[level]
    return {
        "cyl": cfg["maxh_cyl_per_R"] * R,
        "plate": cfg["maxh_plate_per_R"] * R,
        "wall": cfg["maxh_wall_per_R"] * R,
        "tube": cfg["maxh_cyl_per_R"] * R,
    }


def solid_maxh(design: Design, level: str) -> dict[str, float]:
    """Element sizes (mm) at a fidelity level: cylinders, plates, walls (scale with R)."""
    if level not in solid_fidelity_table():
        raise StageError(f"solid FE: no fidelity level {level!r}")
    cfg = solid_fidelity_table()[level]
    h_min = min(h for row in design.h for h in row)
    return {
        "cyl": min(cfg["maxh_cyl_per_R"] * design.R, MAX_ASPECT * h_min),
        "plate": cfg["maxh_plate_per_R"] * design.R,
        "wall": cfg["maxh_wall_per_R"] * design.R,
    }
