"""Where the mold features sit: numbers only, from the design and the process profile.

Body coordinates throughout (docs/conventions.md). Mold A (the tray) is parted on the horizontal
plane through the inlet axis, ``z_in``: the lid below it (pins, bottom face, lower half of the
fitting) and the core above it (cavity core, base, upper half of the fitting). Mold B (the top
plate) is an open tray above ``z = t + L``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sponge_fab.design import Design
from sponge_fab.errors import DesignError
from sponge_fab.geometry.inlet import BARB_BOSS, BARB_MAX_D, BARB_SHANK_LEN
from sponge_fab.geometry.layout import array_size, body_bounds, inlet_frame, pores
from sponge_fab.profiles import ProcessProfile

# Fraction of its radius by which the barb-crest vent sits past the crest (see _fitting_vents).
CREST_VENT_SHIFT = 0.1
Point = tuple[float, float]


@dataclass(frozen=True)
class TrayLayout:
    """Numbers of mold A (mm): outline (x0, y0, x1, y1) of the mold block, ring width, the z
    levels, and where the keys, bolts, spout and vents are (x, y)."""

    outline: tuple[float, float, float, float]
    ring: float
    z_bottom: float  # underside of the lid
    z_part: float  # parting plane (the inlet axis)
    z_open: float  # the tray's open face, t + L
    z_top: float  # top of the core's base
    socket_depth: float
    keys: tuple[Point, ...]
    bolts: tuple[Point, ...]
    spout: Point
    spout_r: float  # radius at the lid's outer face
    vents: tuple[Point, ...]  # through the lid into the bottom plate
    fitting_vents: tuple[tuple[Point, float, float], ...]  # (x, y), radius, z of the fitting top
    seat: float  # how deep the inlet pin sits in the cavity core


@dataclass(frozen=True)
class PlateLayout:
    """Numbers of mold B (mm): outline, floor thickness, alignment pin depth into the tray."""

    outline: tuple[float, float, float, float]
    z_rim: float
    z_floor: float  # the pocket floor (the top plate's top face, L + 2t)
    z_top: float  # the outer face of the floor
    align_depth: float


def tray_layout(design: Design, profile: ProcessProfile) -> TrayLayout:
    """Mold A's numbers. Raises :class:`DesignError` when the inlet boss reaches above the
    tray's open face (the two-pour molds need the whole fitting in the tray)."""
    wall = profile.min_wall_mm
    hole = max(profile.key_diameter_mm, profile.bolt_diameter_mm)
    ring = hole + 2 * wall
    (bx0, by0, _), (bx1, by1, _) = body_bounds(design)
    z_open = design.t + design.L
    frame = inlet_frame(design)
    z_in = frame.origin[2]
    inlet = design.inlet
    if z_in + inlet.boss_d / 2 > z_open:
        raise DesignError(
            f"inlet.z = {inlet.z:g} mm: the boss (diameter {inlet.boss_d:g} mm) reaches "
            f"z = {z_in + inlet.boss_d / 2:g} mm, above the tray's open face z = t + L = {z_open:g} mm; "
            f"the two-pour molds need inlet.z <= {z_open - inlet.boss_d / 2 - design.t - design.L / 2:g} mm"
        )
    _check_core_webs(design, profile)
    socket = profile.socket_depth_mm
    outline = (bx0 - ring, by0 - ring, bx1 + ring, by1 + ring)
    x0, y0, x1, y1 = outline
    half = ring / 2
    bolts = ((x0 + half, y0 + half), (x1 - half, y0 + half), (x1 - half, y1 - half), (x0 + half, y1 - half))
    keys = _keys(design, outline, ring)
    spout, spout_r = _spout(design, profile, 2 * wall)
    vents = _plate_vents(design, profile, spout)
    return TrayLayout(
        outline=outline,
        ring=ring,
        z_bottom=-2 * wall,
        z_part=z_in,
        z_open=z_open,
        z_top=z_open + max(2 * wall, socket + wall),
        socket_depth=socket,
        keys=keys,
        bolts=bolts,
        spout=spout,
        spout_r=spout_r,
        vents=vents,
        fitting_vents=_fitting_vents(design, profile),
        seat=min(1.0, 0.5 * _cavity_gap(design)),
    )


def plate_layout(design: Design, profile: ProcessProfile) -> PlateLayout:
    """Mold B's numbers: a ring of one minimum wall around the block, a floor of two."""
    wall = profile.min_wall_mm
    wx, wy = array_size(design)
    a = design.a
    outline = (-a - wall, -a - wall, wx + a + wall, wy + a + wall)
    z_rim = design.t + design.L
    z_floor = design.L + 2 * design.t
    align = min(profile.align_depth_mm, design.L / 2)
    return PlateLayout(outline, z_rim, z_floor, z_floor + 2 * wall, align)


def check_moldable(
    design: Design, profile: ProcessProfile, _suggest: bool = True
) -> tuple[TrayLayout, PlateLayout]:
    """Every mold rule that numbers alone decide, before any CAD: the inlet boss below the tray's
    open face, the cavity core's webs and the walls against the clearance (:func:`tray_layout`),
    and each mold block against the process's bed. Returns both layouts; raises
    :class:`DesignError` naming the field, the value and the rule.

    A block's size here is its box (the outline, and the height from the lid's underside to the
    parting plane, from there to the core's base, and the plate's rim to its floor), which each
    part reaches or exceeds; :func:`sponge_fab.casting.checks.place_on_bed` checks the parts
    themselves once they are made, so a design passed here is refused there only if a part
    reaches beyond its block (the property test over random designs holds that to none)."""
    lay_a = tray_layout(design, profile)
    lay_b = plate_layout(design, profile)
    blocks = {
        "tray_lid": (lay_a.outline, lay_a.z_part - lay_a.z_bottom),
        "tray_core": (lay_a.outline, lay_a.z_top - lay_a.z_part),
        "top_plate": (lay_b.outline, lay_b.z_top - lay_b.z_rim),
    }
    bx, by, bz = (float(v) for v in profile.bed_mm)
    for name, ((x0, y0, x1, y1), z) in blocks.items():
        x, y = x1 - x0, y1 - y0
        if _fits((x, y, z), profile.bed_mm):
            continue
        raise DesignError(
            f"rows = {design.rows}, cols = {design.cols}, d = {design.d:g} mm: mold part {name} is at "
            f"least {x:.1f} x {y:.1f} x {z:.1f} mm, which does not fit the bed of process "
            f"{profile.name!r} ({bx:g} x {by:g} x {bz:g} mm); "
            + (_other_processes(design, profile) if _suggest else "")
        )
    return lay_a, lay_b


def _fits(size: tuple[float, float, float], bed) -> bool:
    """A block of ``size`` fits ``bed`` as it stands or turned a quarter about z."""
    (x, y, z), (bx, by, bz) = size, (float(v) for v in bed)
    return z <= bz and ((x <= bx and y <= by) or (y <= bx and x <= by))


def _other_processes(design: Design, profile: ProcessProfile) -> str:
    """What to do about a design too large for the bed: the processes whose molds it does fit."""
    from sponge_fab.profiles import load_profile, profile_names

    fitting = []
    for other in profile_names():
        if other == profile.name:
            continue
        try:
            check_moldable(design, load_profile(other), _suggest=False)
        except DesignError:
            continue
        fitting.append(repr(other))
    if fitting:
        return f"process {', '.join(fitting)} fits it; or choose fewer cells or a smaller d"
    return "no bundled process fits it; choose fewer cells or a smaller d, or a profile with a larger bed"


def _check_core_webs(design: Design, profile: ProcessProfile) -> None:
    """The cavity core must stay printable: between two neighbouring holes, and between an outer
    hole and the core's drafted side face at its narrow tip, at least ``min_feature_mm`` of core;
    and every wall must be thicker than the clearance. Raises :class:`DesignError` naming the cell
    and the rule."""
    least = profile.min_feature_mm
    clearance = profile.clearance_mm
    for i, row in enumerate(design.h):
        for j, h in enumerate(row):
            if h <= clearance:  # the pin's socket, one clearance wider than the pin, would cut the core
                raise DesignError(
                    f"h[{i}][{j}] = {h:g} mm: not thicker than the clearance_mm = "
                    f"{clearance:g} mm of process {profile.name!r}; it cannot be molded"
                )
    half_l = design.L / 2
    grow = half_l * math.tan(math.radians(profile.pin_draft_deg))  # hole at the tip
    side = half_l * math.tan(math.radians(profile.draft_deg))  # face moves in
    if design.a - side <= clearance:  # the drafted core's face would reach through the side wall
        raise DesignError(
            f"a = {design.a:g} mm: the side wall is {design.a - side:.3g} mm thick where the cavity "
            f"core's {profile.draft_deg:g} deg draft widens the core over L/2, not "
            f"thicker than the clearance_mm = {clearance:g} mm of process {profile.name!r}; "
            "it cannot be molded"
        )
    by_cell = {(p.row, p.col): p for p in pores(design)}
    for (i, j), p in by_cell.items():
        webs = [
            design.d - p.r_out - by_cell[n].r_out - 2 * grow for n in ((i, j + 1), (i + 1, j)) if n in by_cell
        ]
        webs += [
            design.d / 2 - p.r_out - grow - side
            for edge in (j == 0, i == 0, j == design.cols - 1, i == design.rows - 1)
            if edge
        ]
        for web in webs:
            if web < least:
                raise DesignError(
                    f"h[{i}][{j}] = {design.h[i][j]:g} mm: the cavity core between this cell and its "
                    f"neighbour or the side wall is {web:.2f} mm, thinner than the {least:g} mm process "
                    f"{profile.name!r} can print (min_feature_mm); increase d or reduce R or h"
                )


def _cavity_gap(design: Design) -> float:
    return min(design.d / 2 - p.r_out for p in pores(design))


def _keys(design: Design, outline: tuple[float, float, float, float], ring: float) -> tuple[Point, ...]:
    """Three registration keys on the two ring sides parallel to the inlet axis (so they never
    meet the inlet pin's channel): two on one side at 1/4 and 3/4, one on the other at 1/4. No
    half-turn or mirror of the core maps this set onto itself, so it cannot go on the wrong way."""
    x0, y0, x1, y1 = outline
    half = ring / 2
    if design.inlet.side in ("-x", "+x"):
        xa, xb = x0 + ring, x1 - ring
        xs = [xa + f * (xb - xa) for f in (0.25, 0.75, 0.25)]
        return ((xs[0], y0 + half), (xs[1], y0 + half), (xs[2], y1 - half))
    ya, yb = y0 + ring, y1 - ring
    ys = [ya + f * (yb - ya) for f in (0.25, 0.75, 0.25)]
    return ((x0 + half, ys[0]), (x0 + half, ys[1]), (x1 - half, ys[2]))


def _free_radius(design: Design, x: float, y: float) -> float:
    """Distance (mm) from (x, y) to the nearest pore wall (pin surface) on the bottom plate."""
    return min(math.hypot(p.x - x, p.y - y) - p.r_in for p in pores(design))


def _nodes(design: Design) -> list[Point]:
    return [(k * design.d, m * design.d) for m in range(design.rows + 1) for k in range(design.cols + 1)]


def _spout(design: Design, profile: ProcessProfile, lid: float) -> tuple[Point, float]:
    """The pour spout: at the lattice node nearest the array centre (the plate between four
    pores), radius at the lid's face from the profile, shrunk if its narrow end would touch a
    pin (0.5 mm of plate kept around it)."""
    wx, wy = array_size(design)
    node = min(_nodes(design), key=lambda q: (math.hypot(q[0] - wx / 2, q[1] - wy / 2), q))
    r_wide = profile.pour_diameter_mm / 2
    taper = math.tan(math.radians(profile.pour_taper_deg))
    room = _free_radius(design, *node) - 0.5
    r_narrow = max(0.5 * r_wide, r_wide - lid * taper)
    if r_narrow > room:
        r_wide *= room / r_narrow
    return node, r_wide


def _plate_vents(design: Design, profile: ProcessProfile, spout: Point) -> tuple[Point, ...]:
    """Vents through the lid at every lattice node but the spout's: while the tray cures upside
    down the bottom plate is a flat layer under the lid, so every patch of plate between four
    pores is a high point where air would stay. Nodes where a vent would touch a pin are skipped."""
    r = profile.vent_diameter_mm / 2
    return tuple(q for q in _nodes(design) if q != spout and _free_radius(design, *q) >= r + 0.5)


def _fitting_vents(design: Design, profile: ProcessProfile) -> tuple[tuple[Point, float, float], ...]:
    """Vents at the fitting's high points while the tray cures upside down (its lowest z in body
    coordinates): on the boss (at least ``min_feature_mm`` of mold away from the side wall, so no
    face of the lid is pinched to nothing), and at the crest of the barb."""
    inlet = design.inlet
    frame = inlet_frame(design)
    ox, oy, z_in = frame.origin
    ax, ay, _ = frame.axis
    r_vent = profile.vent_diameter_mm / 2
    keep = profile.min_feature_mm  # mold left between the vent and the side wall
    rb = inlet.boss_d / 2
    r_boss = min(r_vent, 0.75 * rb)
    s_boss = max(BARB_BOSS * inlet.tube_od / 2, r_boss + keep)
    if inlet.fitting == "barb":
        s_step = BARB_BOSS * inlet.tube_od  # where the boss steps down to the barb's shank
        s_boss = _off_the_step(s_boss, r_boss, s_step, keep)
        spots = [(s_boss, r_boss, rb)]
        s_crest = (BARB_BOSS + BARB_SHANK_LEN) * inlet.tube_od
        r_crest = BARB_MAX_D * inlet.tube_od / 2
        r = min(r_vent, 0.75 * r_crest)
        # Centred a little past the crest's step face, not on it: there, the vent polygon's own
        # vertices would lie (to rounding) in the step's plane, nanometres from the vertices the
        # boolean cuts, and the lid would read back with open edges.
        spots.append((s_crest + CREST_VENT_SHIFT * r, r, r_crest))
    else:
        spots = [(max(inlet.boss_length / 2, r_boss + keep), r_boss, rb)]
    return tuple(((ox + ax * s, oy + ay * s), r, z_in - rr) for s, r, rr in spots)


def _off_the_step(s: float, r: float, s_step: float, keep: float) -> float:
    """The boss vent's centre ``s``, moved so that its circle is not tangent to the boss's step
    face at ``s_step``: a circle that ends exactly on the face (tube_od 2.4 mm with the resin
    profile: the vent from s = 0.4 to 2.4 mm, the step at 2.4 mm) leaves the lid touching itself
    along a line, which manifold3d 3.x keeps as coincident vertices and an STL reads back with
    open edges. The circle ends :data:`CREST_VENT_SHIFT` of its radius short of the face where
    ``keep`` of mold still stands against the wall, else as far past it."""
    gap = CREST_VENT_SHIFT * r
    if abs(s + r - s_step) >= gap:
        return s
    inside = s_step - r - gap
    return inside if inside - r >= keep else s_step - r + gap
