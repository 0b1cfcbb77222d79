"""The pneumatic inlet as a solid of revolution: boss + barb, or boss with a push-fit socket.

Both are described in the inlet's own axial coordinate ``s`` (mm, 0 at the side wall's outer
face, growing outwards; see :class:`~sponge_fab.geometry.layout.InletFrame`) as piecewise-linear
radius profiles. The mesh builder revolves them, the CAD builder revolves them, and the closed-form
volume integrates them, so the three cannot disagree.

Proportions, in units of the tube's outer diameter D (``inlet.tube_od``):

* bore (``inlet.bore_d``) 0.5 D, through the wall and the whole fitting;
* boss: diameter ``inlet.boss_d`` = D + 4 mm; the fitting stands ``inlet.boss_length`` = 2.5 D
  out of the wall;
* barb: boss for the first D, a shank of 0.7 D for 0.5 D, then a cone from 0.8 D down to 0.65 D at
  the tip (for tubing of inner diameter about 0.6-0.7 D, e.g. 4 x 2.5 mm);
* push-fit: the boss runs the full length and carries a socket of 0.95 D (5 % interference, the
  elastomer grips the tube) and 2 D deep; the bore continues behind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sponge_fab.design import Design
from sponge_fab.geometry.layout import cavity_gap

BARB_BOSS = 1.0  # boss length before the barb, x D
BARB_SHANK_D = 0.70
BARB_SHANK_LEN = 0.5
BARB_MAX_D = 0.80
BARB_TIP_D = 0.65
SOCKET_D = 0.95
SOCKET_DEPTH = 2.0
# How far (mm) the passage tool reaches past the fitting's tip, so no boolean meets a coplanar face.
OVERSHOOT_MM = 1.0


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear radius profile r(s): points (s, r) in mm with increasing s (a step is
    two points at the same s)."""

    points: tuple[tuple[float, float], ...]

    def max_radius(self) -> float:
        """Largest radius (mm) of the profile."""
        return max(r for _, r in self.points)

    def half_section(self) -> list[tuple[float, float]]:
        """The closed polygon (r, s) between the axis and r(s), repeated points dropped: what is
        revolved about the axis to make the solid."""
        pts = [(0.0, self.points[0][0]), *((r, s) for s, r in self.points), (0.0, self.points[-1][0])]
        return [pts[0]] + [p for q, p in zip(pts, pts[1:], strict=False) if p != q]

    def without_inner_rings(self) -> Profile:
        """The same r(s) without the points inside a run of constant radius: each such point would
        only add a ring of vertices to the revolved solid."""
        pts = self.points
        keep = [pts[0]]
        keep += [q for p, q, n in zip(pts, pts[1:], pts[2:], strict=False) if not p[1] == q[1] == n[1]]
        return Profile((*keep, pts[-1]) if len(pts) > 1 else pts)

    def volume(self) -> float:
        """Volume (mm^3) of the solid of revolution under r(s): a sum of frustums."""
        vol = 0.0
        for (s0, r0), (s1, r1) in zip(self.points, self.points[1:], strict=False):
            vol += math.pi * (s1 - s0) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0
        return vol


def outer_profile(design: Design) -> Profile:
    """Outside of the fitting, from the wall face (s = 0) to its tip (s = boss_length)."""
    inlet = design.inlet
    big_d, rb, length = inlet.tube_od, inlet.boss_d / 2, inlet.boss_length
    if inlet.fitting == "push-fit":
        return Profile(((0.0, rb), (length, rb)))
    s1 = BARB_BOSS * big_d
    s2 = s1 + BARB_SHANK_LEN * big_d
    shank, top, tip = BARB_SHANK_D * big_d / 2, BARB_MAX_D * big_d / 2, BARB_TIP_D * big_d / 2
    return Profile(((0.0, rb), (s1, rb), (s1, shank), (s2, shank), (s2, top), (length, tip)))


def passage_profile(design: Design) -> Profile:
    """The air passage through the fitting (bore, and the socket of a push-fit), s = 0 .. tip."""
    inlet = design.inlet
    rb, length = inlet.bore_d / 2, inlet.boss_length
    if inlet.fitting == "push-fit":
        s_socket = length - SOCKET_DEPTH * inlet.tube_od
        rs = SOCKET_D * inlet.tube_od / 2
        return Profile(((0.0, rb), (s_socket, rb), (s_socket, rs), (length, rs)))
    return Profile(((0.0, rb), (length, rb)))


def fitting_volume(design: Design) -> float:
    """Elastomer volume (mm^3) of the fitting outside the wall (boss + barb/socket, minus the
    passage)."""
    return outer_profile(design).volume() - passage_profile(design).volume()


def fitting_tool(design: Design) -> Profile:
    """The fitting as a boolean tool: :func:`outer_profile` reaching ``a/2`` back into the side
    wall, so the union shares no face with the wall (that part adds no volume)."""
    prof = outer_profile(design)
    # No ring of vertices at s = 0: it would lie, to rounding, in the wall's outer face, beside the
    # ring the union cuts there, nanometres apart; a float32 STL merges such pairs (open edges).
    return Profile(((-design.a / 2, prof.points[0][1]), *prof.points)).without_inner_rings()


def passage_tool(design: Design) -> Profile:
    """The passage as a boolean tool: the bore through the wall (s = -a) and a little into the
    cavity (never reaching a cylinder: half the cylinder-to-wall gap at most), the fitting's
    passage, and past the tip by ``OVERSHOOT_MM``."""
    prof = passage_profile(design)
    into_cavity = -design.a - min(0.25, cavity_gap(design) / 2)
    s_end, r_end = prof.points[-1]
    tool = Profile(((into_cavity, prof.points[0][1]), *prof.points, (s_end + OVERSHOOT_MM, r_end)))
    return tool.without_inner_rings()  # no rings on the wall's faces or at the tip (see above)
