"""Casting strategies: each turns (design, process profile) into a :class:`MoldSet`.

``two-pour`` (the default, the published two-step mold-and-cast process): mold A casts the open
tray upside down, mold B casts the top plate, and the cured tray is bonded onto the cured plate
with a thin coat of fresh elastomer while mold B's alignment pins hold every pore in line.
"""

from __future__ import annotations

from collections.abc import Callable

from sponge_fab.casting import plan
from sponge_fab.casting.layout import plate_layout, tray_layout
from sponge_fab.casting.model import MoldSet, Pour
from sponge_fab.casting.top_plate import plate_cast, plate_part
from sponge_fab.casting.tray import sprue_channels, tray_cast, tray_parts
from sponge_fab.design import Design
from sponge_fab.profiles import ProcessProfile

DEFAULT_STRATEGY = "two-pour"


def two_pour(design: Design, profile: ProcessProfile) -> MoldSet:
    """Mold A (tray: lid, core, inlet pin) and mold B (top plate), with three pours: ``tray``,
    ``top-plate`` and the ``bond`` coat that joins them."""
    lay_a = tray_layout(design, profile)
    lay_b = plate_layout(design, profile)
    parts = (*tray_parts(design, profile, lay_a), plate_part(design, profile, lay_b))
    z_open = design.t + design.L
    pours = (
        Pour(
            "tray",
            f"bottom plate, side walls, cylinder walls and inlet fitting (z = 0 .. {z_open:g} mm)",
            tray_cast(design, profile, lay_a),
            plan.tray_volume_mm3(design),
            sprue_channels(profile, lay_a),
            up=(0.0, 0.0, -1.0),
        ),
        Pour(
            "top-plate",
            f"top plate with its pores (z = {z_open:g} .. {z_open + design.t:g} mm)",
            plate_cast(design, profile, lay_b),
            plan.top_plate_volume_mm3(design),
            None,
            up=(0.0, 0.0, -1.0),
        ),
        Pour(
            "bond",
            f"joint between the tray's open face and the top plate (z = {z_open:g} mm)",
            None,
            plan.joint_area_mm2(design) * profile.bond_layer_mm,
            None,
            up=(0.0, 0.0, -1.0),
            present=("tray", "top-plate"),
            mold="top-plate",
        ),
    )
    info = {"tray": lay_a, "plate": lay_b}
    return MoldSet(DEFAULT_STRATEGY, profile, parts, pours, info)


# The names are also in sponge_fab.choices.STRATEGY_NAMES (the CLI reads them without this module).
STRATEGIES: dict[str, Callable[[Design, ProcessProfile], MoldSet]] = {"two-pour": two_pour}
