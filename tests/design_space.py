"""Random designs across the whole design space, valid and not, and the one question asked of each:
is it refused before any CAD (by the design model, or by the mold rules that numbers decide; exit
2), or does it build body and molds (``build --no-fe`` without the report)? A refusal after the
CAD, or any other failure, is an error. Used by tests/test_property_build.py (50 designs in the
fast suite, 1,000 in the soak)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import strategies as st

from sponge_fab.analytical import predict
from sponge_fab.casting.export import export_molds
from sponge_fab.casting.layout import check_moldable
from sponge_fab.design import design_from_dict
from sponge_fab.design.model import INLET_MARGIN_MM, MIN_L_OVER_R
from sponge_fab.errors import DesignError
from sponge_fab.planning import pressure_windows
from sponge_fab.profiles import load_profile, profile_names

REFUSED = "refused by validation"
REFUSED_BY_MOLD_RULES = "refused by the mold rules, before any CAD"
BUILT = "accepted and built"


@st.composite
def designs(draw) -> dict:
    """A design file's mapping: 1-8 rows and cols, every size, per-cell h, every inlet side, offset
    and z; each drawn over a range that straddles its rule, so that a good share is refused."""
    rows, cols = draw(st.integers(1, 8)), draw(st.integers(1, 8))
    # R up to 20 mm, or less for large arrays: most designs fit a printer's bed, some do not
    R = draw(st.floats(1.0, min(20.0, max(1.0, 90.0 / max(rows, cols)))))
    h = [[draw(st.floats(0.3, 0.45 * R)) for _ in range(cols)] for _ in range(rows)]
    if draw(st.integers(0, 19)) == 7:  # now and then a wall out of its range (else the molds' range)
        h[rows - 1][cols - 1] = draw(st.sampled_from([0.0, -0.5, R, 1.2 * R]))
    gap = draw(st.floats(-0.5, 0.8)) if draw(st.integers(0, 9)) == 7 else draw(st.floats(0.8, 12.0))
    d = 2 * R + max(map(max, h)) + gap
    t = draw(st.floats(0.5, 6.0))
    a = draw(st.floats(0.3, 1.5)) if draw(st.integers(0, 9)) == 7 else draw(st.floats(1.5, 8.0))
    tube = draw(st.floats(1.0, 8.0))
    bore_d, boss_d = tube / 2, tube + 4
    # the inlet fits (on the wall, and below the tray's open face for two-pour molds); a shell
    L_min = max(bore_d + 2 * INLET_MARGIN_MM, boss_d - t, MIN_L_OVER_R * R)
    L = draw(st.floats(2.0, 80.0)) if draw(st.integers(0, 9)) == 7 else L_min + draw(st.floats(0.05, 70.0))
    z_max = min(L / 2 - bore_d / 2 - INLET_MARGIN_MM, L / 2 + t - boss_d / 2)
    side = draw(st.sampled_from(["-x", "+x", "-y", "+y"]))
    wall = cols * d if side.endswith("y") else rows * d
    return {
        "name": "prop",
        "material": "elite-double-8",
        "rows": rows,
        "cols": cols,
        "d": d,
        "R": R,
        "L": L,
        "t": t,
        "a": a,
        "h": h,
        "process": draw(st.sampled_from(profile_names())),
        "inlet": {
            "side": side,
            "tube_od": tube,
            "fitting": draw(st.sampled_from(["barb", "push-fit"])),
            "z": draw(st.floats(-1.1, 1.1)) * max(z_max, 0.0),
            "offset": draw(st.floats(-1.1, 1.1)) * max(wall / 2 - boss_d / 2, 0.0),
        },
    }


def build_or_refuse(data: dict, out: Path | None = None) -> str:
    """:data:`REFUSED` if validation refuses ``data``; :data:`REFUSED_BY_MOLD_RULES` if
    :func:`check_moldable` does (both before any CAD, exit 2, nothing written); :data:`BUILT` once
    body (STEP, STL, 3MF) and molds are built, checked, written and read back. A DesignError
    after that point is a late refusal (issue 40: 32 of 60 designs were refused only by the molds
    stage, after the body was made) and raises AssertionError; any other exception propagates
    (a valid design that fails, exit 1)."""
    try:
        design = design_from_dict(data)
    except DesignError:
        return REFUSED
    predict(design)
    pressure_windows(design)
    try:
        check_moldable(design, load_profile(design.process))
    except DesignError:
        return REFUSED_BY_MOLD_RULES
    with tempfile.TemporaryDirectory() as tmp:
        try:
            export_molds(design, Path(out or tmp) / "out")
        except DesignError as exc:
            raise AssertionError(f"refused after the CAD: {exc}\ndesign: {data}") from None
    return BUILT
