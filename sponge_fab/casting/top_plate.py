"""Mold B: an open tray that casts the top plate with its pore pins, and then holds the cured
tray in register while it is bonded on.

One printed part (``top_plate``, leaves along +z): the pocket (the plate's top face and edges) and
one pin per pore, drafted by ``draft_deg`` with the nominal radius ``R - h_ij/2`` at the plate's
mid-thickness. Below the plate each pin goes on as an alignment pin, ``clearance_mm`` thinner than
the tray's pore, so the cured tray slides over the pins onto the plate with every pore in line.
A rib on the ring marks the side where the tray's inlet goes.
"""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np

from sponge_fab.casting import features as ft
from sponge_fab.casting.layout import PlateLayout
from sponge_fab.casting.model import MoldPart
from sponge_fab.casting.tray import at_origin, pin_radii
from sponge_fab.design import Design
from sponge_fab.geometry.layout import array_size, pores, segments
from sponge_fab.profiles import ProcessProfile


def plate_pins(
    design: Design, profile: ProcessProfile, lay: PlateLayout, with_alignment: bool = True
) -> mf.Manifold:
    """The pore pins of mold B (mm): drafted through the plate (narrow end down, towards the
    tray), then the alignment pins into the tray's pores."""
    k = math.tan(math.radians(profile.draft_deg))
    c = profile.clearance_mm
    z_mid = (lay.z_rim + lay.z_floor) / 2
    z_root = lay.z_floor + 0.5  # into the floor, so each pin is one with the mold
    solids = []
    for p in pores(design):
        r_rim = p.r_in + k * (lay.z_rim - z_mid)
        n = segments(p.r_out)  # the body's pore polygon
        solids.append(ft.pin(p.x, p.y, lay.z_rim, z_root, r_rim, p.r_in + k * (z_root - z_mid), n))
        if with_alignment:
            r_tray = pin_radii(design, profile, p.r_in, lay.z_rim, lay.z_rim)[0]
            r_align = min(r_tray - c, r_rim)
            solids.append(ft.pin(p.x, p.y, lay.z_rim - lay.align_depth, lay.z_rim + 0.5, r_align))
    return ft.union(solids)


def plate_cast(design: Design, profile: ProcessProfile, lay: PlateLayout) -> mf.Manifold:
    """The top plate as mold B casts it (mm)."""
    wx, wy = array_size(design)
    a = design.a
    plate = ft.box((-a, -a, lay.z_rim), (wx + a, wy + a, lay.z_floor))
    return plate - plate_pins(design, profile, lay, with_alignment=False)


def plate_part(design: Design, profile: ProcessProfile, lay: PlateLayout) -> MoldPart:
    """Mold B in cast pose, printed upside down (its outer face on the bed, pocket up)."""
    wx, wy = array_size(design)
    a = design.a
    x0, y0, x1, y1 = lay.outline
    wall = profile.min_wall_mm
    body = ft.box((x0, y0, lay.z_rim), (x1, y1, lay.z_top))
    body = body - ft.box((-a, -a, lay.z_rim - 1.0), (wx + a, wy + a, lay.z_floor))
    body = body + plate_pins(design, profile, lay) + _inlet_mark(design, lay, wall)
    rot = np.diag([1.0, -1.0, -1.0, 1.0])
    return MoldPart(
        "top_plate",
        "top-plate",
        body,
        (0.0, 0.0, 1.0),
        0,
        at_origin(body, rot),
        "mold B: pocket and pore pins of the top plate, alignment pins for the tray",
    )


def _inlet_mark(design: Design, lay: PlateLayout, wall: float) -> mf.Manifold:
    """A rib on the middle of the ring's outer face on the inlet side, the mold's full height:
    it shows which way the tray goes on, thins no wall, and prints without support."""
    x0, y0, x1, y1 = lay.outline
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    out, w = wall, 2 * wall
    z0, z1 = lay.z_rim, lay.z_top
    return {
        "-x": ft.box((x0 - out, cy - w / 2, z0), (x0 + 0.5, cy + w / 2, z1)),
        "+x": ft.box((x1 - 0.5, cy - w / 2, z0), (x1 + out, cy + w / 2, z1)),
        "-y": ft.box((cx - w / 2, y0 - out, z0), (cx + w / 2, y0 + 0.5, z1)),
        "+y": ft.box((cx - w / 2, y1 - 0.5, z0), (cx + w / 2, y1 + out, z1)),
    }[design.inlet.side]
