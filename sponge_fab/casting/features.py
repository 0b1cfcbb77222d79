"""Mold features as pure manifold3d solids (mm): boxes, drafted pins and cores, the inlet pin,
pour spout and vents. No design logic here, only shapes and their parameters.

Draft convention: a drafted solid keeps its nominal size at mid-height and tapers towards the end
that leaves the cast first, so a first-order volume change cancels over its height.
"""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np

from sponge_fab.geometry.inlet import Profile
from sponge_fab.geometry.layout import segments
from sponge_fab.geometry.manifold_api import section
from sponge_fab.geometry.mesh import _revolve  # the body's inlet revolve, reused as is


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> mf.Manifold:
    """The axis-aligned box [lo, hi] (mm)."""
    size = [h - lo_ for lo_, h in zip(lo, hi, strict=True)]
    if min(size) <= 0:
        raise ValueError(f"box {lo} .. {hi} is empty")
    return mf.Manifold.cube(size).translate(lo)


def pin(
    x: float, y: float, z0: float, z1: float, r0: float, r1: float | None = None, n: int | None = None
) -> mf.Manifold:
    """A vertical (possibly conical) pin from z0 (radius r0) to z1 (radius r1, default r0)."""
    r1 = r0 if r1 is None else r1
    n = n or segments(max(r0, r1))
    return mf.Manifold.cylinder(z1 - z0, r0, r1, n).translate((x, y, z0))


def drafted_block(
    x0: float, y0: float, x1: float, y1: float, z0: float, z1: float, draft_deg: float, narrow_at_bottom: bool
) -> mf.Manifold:
    """A box whose four side faces lean by ``draft_deg``, nominal size at mid-height, narrower at
    the bottom (``narrow_at_bottom``) or at the top."""
    delta = 0.5 * (z1 - z0) * math.tan(math.radians(draft_deg))
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    sign = 1.0 if narrow_at_bottom else -1.0
    bx, by = hx - sign * delta, hy - sign * delta
    tx, ty = hx + sign * delta, hy + sign * delta
    rect = np.array([(-bx, -by), (bx, -by), (bx, by), (-bx, by)], dtype=float)
    solid = mf.Manifold.extrude(section([rect]), z1 - z0, scale_top=(tx / bx, ty / by))
    return solid.translate((cx, cy, z0))


def revolve_x(profile: Profile, n: int | None = None) -> mf.Manifold:
    """The solid of revolution of r(s) about the local z axis (z = s), built by the geometry
    layer's own revolve (same polygon as the body's inlet), for :func:`axis_matrix`."""
    return _revolve(profile, n or segments(profile.max_radius()))


def axis_matrix(origin: tuple[float, float, float], axis: tuple[float, float, float]) -> np.ndarray:
    """The 3x4 affine map from a local frame (z along ``axis``, x = +z of the body) into the
    body's frame, with the local origin at ``origin``. Same frame as the geometry layer's inlet."""
    ax = np.array(axis, dtype=float)
    e1 = np.array((0.0, 0.0, 1.0))
    e2 = np.cross(ax, e1)
    return np.column_stack((e1, e2, ax, np.array(origin, dtype=float)))


def cone_hole(
    x: float, y: float, z_wide: float, z_narrow: float, r_wide: float, taper_deg: float
) -> mf.Manifold:
    """A tapered pour hole: radius ``r_wide`` at ``z_wide``, narrowing by ``taper_deg`` (half
    angle) to ``z_narrow``; returned with the radius it reaches there."""
    r_narrow = max(0.5 * r_wide, r_wide - abs(z_wide - z_narrow) * math.tan(math.radians(taper_deg)))
    z0, z1 = sorted((z_wide, z_narrow))
    r0, r1 = (r_wide, r_narrow) if z_wide < z_narrow else (r_narrow, r_wide)
    return pin(x, y, z0, z1, r0, r1)


def union(solids: list[mf.Manifold]) -> mf.Manifold:
    """Union of many solids in one batch (empty list: the empty manifold)."""
    if not solids:
        return mf.Manifold()
    return mf.Manifold.batch_boolean(solids, mf.OpType.Add)
