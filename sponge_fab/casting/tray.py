"""Mold A: casts the open tray (bottom plate, side walls, cylinder walls, inlet fitting).

Three printed parts, parted on the horizontal plane through the inlet axis:

* ``tray_lid`` (leaves along -z): the bottom face, the side walls' outer faces below the inlet
  axis, the lower half of the fitting, one pin per pore (radius ``R - h_ij/2``) whose tip sits in
  a socket of the core's base, three registration keys, the pour spout and the vents;
* ``tray_core`` (leaves along +z): the negative of the cavity with a hole of radius ``R + h_ij/2``
  at each cell, hung from a base that forms the tray's open face, the side walls' outer faces
  above the inlet axis and the upper half of the fitting;
* ``inlet_pin`` (leaves along the inlet axis): forms the bore through the side wall and the
  fitting; its tip sits in the core, its head stops on the mold's face.

Draft: the core's four outer faces (the side walls' inner faces) lean by ``draft_deg`` with the
nominal size at mid-height. Pins and the core's holes lean by ``pin_draft_deg`` (0 in the shipped
profiles), both the same way, so the wall thickness ``h`` stays exact and only ``R`` moves.
"""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np

from sponge_fab.casting import features as ft
from sponge_fab.casting.layout import TrayLayout
from sponge_fab.casting.model import MoldPart
from sponge_fab.design import Design
from sponge_fab.geometry.inlet import Profile, passage_profile
from sponge_fab.geometry.layout import array_size, inlet_frame, pores, segments
from sponge_fab.geometry.manifold_api import disjoint_union, section
from sponge_fab.geometry.mesh import fitting
from sponge_fab.profiles import ProcessProfile

HEAD_THICKNESS_MM = 3.0


def envelope(design: Design) -> mf.Manifold:
    """The tray's outside (mm): the walled block up to the open face, with the inlet fitting."""
    wx, wy = array_size(design)
    a = design.a
    block = ft.box((-a, -a, 0.0), (wx + a, wy + a, design.t + design.L))
    return block + fitting(design)


def pin_radii(
    design: Design, profile: ProcessProfile, r_nominal: float, z0: float, z1: float
) -> tuple[float, float]:
    """Radii at z0 and z1 of a pore pin or core hole of nominal radius ``r_nominal`` (mm),
    narrowing upwards by ``pin_draft_deg``, nominal at the cylinders' mid-height."""
    k = math.tan(math.radians(profile.pin_draft_deg))
    z_mid = design.t + design.L / 2
    return r_nominal - k * (z0 - z_mid), r_nominal - k * (z1 - z_mid)


def pore_pins(
    design: Design, profile: ProcessProfile, z0: float, z1: float, grow: float = 0.0
) -> mf.Manifold:
    """One pin per pore from z0 to z1 (radius ``R - h_ij/2``, drafted), grown by ``grow`` (mm)."""
    solids = []
    for p in pores(design):
        r0, r1 = pin_radii(design, profile, p.r_in, z0, z1)
        # the body's pores use the outer radius's segment count: the same polygon, no slivers
        solids.append(ft.pin(p.x, p.y, z0, z1, r0 + grow, r1 + grow, segments(p.r_out)))
    return disjoint_union(solids)


def cavity_core(design: Design, profile: ProcessProfile) -> mf.Manifold:
    """The negative of the cavity (z = t .. t + L, reaching 1 mm into the base): outer faces
    drafted by ``draft_deg``, a hole of radius ``R + h_ij/2`` at each cell."""
    wx, wy = array_size(design)
    z0, z1 = design.t, design.t + design.L
    draft = profile.draft_deg
    block = ft.drafted_block(0.0, 0.0, wx, wy, z0, z1, draft, narrow_at_bottom=True)
    block = block + ft.box((0.0, 0.0, z1 - 0.5), (wx, wy, z1 + 1.0))
    holes = []
    for p in pores(design):
        r0, r1 = pin_radii(design, profile, p.r_out, z0 - 1.0, z1 + 1.0)
        holes.append(ft.pin(p.x, p.y, z0 - 1.0, z1 + 1.0, r0, r1))
    return block - disjoint_union(holes)


def _pin_profile(design: Design, lay: TrayLayout, grow: float = 0.0) -> tuple[Profile, float]:
    """The inlet pin's r(s) in the inlet frame: seated ``lay.seat`` in the core, the passage
    through the wall and fitting, on through the mold ring, then a head. Returns the profile and
    the s of the mold's outer face."""
    passage = passage_profile(design)
    s_face = design.inlet.boss_length + lay.ring
    r_end = passage.points[-1][1]
    r_head = max(2.5 * r_end, r_end + 3.0)
    pts = [(-design.a - lay.seat - grow, passage.points[0][1] + grow)]
    pts += [(s, r + grow) for s, r in passage.points]
    if grow:
        pts.append((s_face + HEAD_THICKNESS_MM + 1.0, r_end + grow))
    else:
        pts += [(s_face, r_end), (s_face, r_head), (s_face + HEAD_THICKNESS_MM, r_head)]
    return Profile(tuple(pts)), s_face


def _on_axis(design: Design, solid: mf.Manifold) -> mf.Manifold:
    frame = inlet_frame(design)
    return solid.transform(ft.axis_matrix(frame.origin, frame.axis))


def inlet_pin(design: Design, lay: TrayLayout) -> mf.Manifold:
    """The inlet pin in cast pose (mm)."""
    prof, _ = _pin_profile(design, lay)
    return _on_axis(design, ft.revolve_x(prof))


def inlet_channel(design: Design, lay: TrayLayout, clearance: float) -> mf.Manifold:
    """The pin grown by ``clearance``: what the lid and the core leave free for it."""
    prof, _ = _pin_profile(design, lay, grow=clearance)
    return _on_axis(design, ft.revolve_x(prof))


def socket_roof(design: Design, lay: TrayLayout, clearance: float) -> mf.Manifold:
    """The teardrop point over the inlet pin's socket in the cavity core (mm, cast pose).

    The core prints upside down, so its horizontal socket for the pin's tip would have a flat
    half-bore roof (radius ``r + clearance``, about 1.2 mm) that a slicer supports with a column
    inside the channel. Cut away with this 90-degree point (two 45-degree faces tangent to the
    bore, pointing down in cast pose, i.e. up on the printer's bed) the roof supports itself. It
    spans the socket only, from the pin's tip to the wall's inner face, so the bore through the
    wall stays round."""
    rho = passage_profile(design).points[0][1] + clearance
    # Local frame of ft.axis_matrix: x = body +z, z = s along the inlet axis. The flanks run along
    # the bore's 45-degree tangents, taken 1 % outside it so that no vertex of the bore's polygon
    # lies on them; the ends run 0.05 mm past the socket's floor and 0.3 mm past the wall's
    # inner face, so no face of the cut lies in a face of the core.
    k = 1.01 * rho / math.sqrt(2.0)
    d = 0.1 * k
    tri = section(
        [np.array([(0.0, 0.0), (-(k - d), -(k + d)), (-2.0 * k, 0.0), (-(k - d), k + d)])],
        even_odd=True,
    )
    s0, s1 = -design.a - lay.seat - clearance - 0.05, -design.a + 0.3
    return _on_axis(design, mf.Manifold.extrude(tri, s1 - s0).translate((0.0, 0.0, s0)))


def tray_cast(design: Design, profile: ProcessProfile, lay: TrayLayout) -> mf.Manifold:
    """The tray as this mold casts it (mm): the envelope minus the drafted core, the pins and the
    inlet pin."""
    pins = pore_pins(design, profile, -1.0, lay.z_open + 1.0)
    return envelope(design) - cavity_core(design, profile) - pins - inlet_pin(design, lay)


def tray_parts(design: Design, profile: ProcessProfile, lay: TrayLayout) -> list[MoldPart]:
    """The three parts of mold A in cast pose, with their pull directions and print poses."""
    c = profile.clearance_mm
    x0, y0, x1, y1 = lay.outline
    env = envelope(design)
    channel = inlet_channel(design, lay, c)
    bolts = disjoint_union(
        [ft.pin(x, y, lay.z_bottom - 1, lay.z_top + 1, profile.bolt_diameter_mm / 2) for x, y in lay.bolts]
    )
    key_r = profile.key_diameter_mm / 2
    key_h = profile.key_height_mm
    draft = profile.draft_deg
    # keys: full radius at the parting plane, drafted towards the tip
    k = math.tan(math.radians(draft))
    keys = disjoint_union(
        [
            ft.pin(x, y, lay.z_part - 1.0, lay.z_part + key_h, key_r + k, key_r - k * key_h)
            for x, y in lay.keys
        ]
    )
    key_sockets = disjoint_union(
        [ft.pin(x, y, lay.z_part - 1.0, lay.z_part + key_h + c, key_r + c) for x, y in lay.keys]
    )

    lid = ft.box((x0, y0, lay.z_bottom), (x1, y1, lay.z_part)) - env
    lid = lid + pore_pins(design, profile, lay.z_bottom / 2, lay.z_open + lay.socket_depth)
    lid = lid + keys
    lid = lid - channel - bolts - _lid_holes(profile, lay)

    core = ft.box((x0, y0, lay.z_part), (x1, y1, lay.z_top)) - env
    core = core + cavity_core(design, profile)
    core = core - pore_pins(design, profile, lay.z_open - 0.5, lay.z_open + lay.socket_depth + c, grow=c)
    core = core - key_sockets - channel - socket_roof(design, lay, c) - bolts

    pin = inlet_pin(design, lay)
    return [
        MoldPart(
            "tray_lid",
            "tray",
            lid,
            (0.0, 0.0, -1.0),
            1,
            _flat(lid, flip=False),
            "lid of mold A: bottom face, pore pins, keys, pour spout and vents",
        ),
        MoldPart(
            "tray_core",
            "tray",
            core,
            (0.0, 0.0, 1.0),
            2,
            _flat(core, flip=True),
            "core of mold A: cavity core with a hole per cell, base and upper frame",
        ),
        MoldPart(
            "inlet_pin",
            "tray",
            pin,
            inlet_frame(design).axis,
            0,
            _pin_pose(design, pin),
            "inlet pin: forms the bore through the side wall and the fitting",
        ),
    ]


def _plate_holes(profile: ProcessProfile, lay: TrayLayout) -> list[mf.Manifold]:
    """The tapered pour spout and the plate vents, through the lid slab and 0.5 mm on."""
    taper = profile.pour_taper_deg
    r_vent = profile.vent_diameter_mm / 2
    holes = [ft.cone_hole(*lay.spout, lay.z_bottom - 0.5, 0.5, lay.spout_r, taper)]
    return holes + [ft.pin(x, y, lay.z_bottom - 1.0, 0.5, r_vent) for x, y in lay.vents]


def _fitting_vent_holes(lay: TrayLayout, z0: float, reach: float) -> list[mf.Manifold]:
    """The fitting's vents from ``z0`` up to ``reach`` mm past the fitting's lowest point."""
    return [ft.pin(x, y, z0, z_high + reach, r) for (x, y), r, z_high in lay.fitting_vents]


def _lid_holes(profile: ProcessProfile, lay: TrayLayout) -> mf.Manifold:
    """Everything cut through the lid from its outer face: spout and vents."""
    return disjoint_union(_plate_holes(profile, lay) + _fitting_vent_holes(lay, lay.z_bottom - 1.0, 0.5))


def sprue_channels(profile: ProcessProfile, lay: TrayLayout) -> mf.Manifold:
    """The spout and vent channels outside the body (mm): what fills with elastomer beyond the
    tray and is cut off after demolding."""
    slab = ft.box((-1e4, -1e4, lay.z_bottom), (1e4, 1e4, 0.0))
    plate = disjoint_union(_plate_holes(profile, lay)) ^ slab
    return plate + disjoint_union(_fitting_vent_holes(lay, lay.z_bottom, 0.0))


def _flat(solid: mf.Manifold, flip: bool) -> np.ndarray:
    """Print pose: as cast (lid) or turned over about x (core, its base then lies on the bed),
    moved so its minimum corner is at the origin."""
    rot = np.diag([1.0, -1.0, -1.0, 1.0]) if flip else np.eye(4)
    return at_origin(solid, rot)


def at_origin(solid: mf.Manifold, rot: np.ndarray) -> np.ndarray:
    """The 4x4 pose ``rot`` followed by the move that puts the solid's minimum corner at 0."""
    lo = np.array(solid.transform(rot[:3, :]).bounding_box()[:3])
    move = np.eye(4)
    move[:3, 3] = -lo
    return move @ rot


def _pin_pose(design: Design, pin: mf.Manifold) -> np.ndarray:
    """Print pose of the inlet pin: head down on the bed, the rod standing up."""
    frame = inlet_frame(design)
    m = np.eye(4)
    m[:3, :] = ft.axis_matrix(frame.origin, frame.axis)  # local -> body
    flip = np.diag([1.0, -1.0, -1.0, 1.0])  # local s -> -z: the head (largest s) at the bottom
    return at_origin(pin, flip @ np.linalg.inv(m))
