"""The pores' cross-sections at mid-height along an inflation path: widths and contact onsets.

A pore is the bore inside a cylinder wall (radius ``R - h/2`` at rest); an object held in it (a
test tube, a piece of tubing) sits on the pore's axis. At each converged state the pore's section
at mid-height is a closed polygon: the points where the pore face's mesh edges cross the
mid-height plane at rest, each moved by the displacement interpolated along its edge, taken in
the order of their angle about the axis. Of that polygon:

* the **caliper widths**: the distance between the two parallel lines that touch it, in every
  direction; the smallest and the largest are the pore's smallest and largest width (a two-lobe
  pore closes to a slot: smallest width falls, largest rises);
* the **inscribed width**: twice the distance from the axis at rest to the nearest point of the
  polygon, i.e. the diameter of the largest circle about the axis inside the pore. An object of
  diameter D on the axis is first touched when this width falls to D: the **contact onset**. It
  is an onset only: no contact is modelled (no friction, no force, the wall does not feel the
  object), so it is the pressure at which the pore reaches the object, not a grasp force.

Mid-height is where a clamped cylinder's buckling lobes are deepest (``sin(pi z / L)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# caliper directions over half a turn (the width in direction theta equals that in theta + pi)
DIRECTIONS = 180


@dataclass(frozen=True)
class PoreSection:
    """Widths (mm) of one pore's mid-height section in one state."""

    min_width_mm: float
    max_width_mm: float
    inscribed_mm: float


@dataclass(frozen=True)
class PlaneCut:
    """Where a triangulated surface's edges cross a plane z = level: edge ends ``a``, ``b`` (vertex
    numbers) and the fraction ``t`` along a -> b; one entry per edge, in angle order about the
    axis (cx, cy)."""

    a: np.ndarray
    b: np.ndarray
    t: np.ndarray

    def points(self, xyz: np.ndarray) -> np.ndarray:
        """The crossing points (k, 3) for vertex values ``xyz`` (positions or displacements)."""
        return (1.0 - self.t)[:, None] * xyz[self.a] + self.t[:, None] * xyz[self.b]


def pore_section(
    cut: PlaneCut, rest: np.ndarray, u: np.ndarray, cx: float, cy: float, radius: float
) -> PoreSection:
    """The widths of one pore in the state ``u`` (vertex displacements, mm, from the ``rest``
    vertex positions): each crossing of the mid-height plane at rest is put on the pore's circle
    (``radius`` about (cx, cy): the mesh's straight edges lie inside it), moved by ``u``
    interpolated along its edge, and the points are joined by :func:`smooth_curve`."""
    p = cut.points(rest)[:, :2] - (cx, cy)
    angles = np.arctan2(p[:, 1], p[:, 0])
    on_circle = np.column_stack([np.cos(angles), np.sin(angles)]) * radius + (cx, cy)
    moved = on_circle + cut.points(u)[:, :2]
    return section(smooth_curve(moved, angles), cx, cy)


def plane_cut(triangles: np.ndarray, rest: np.ndarray, level: float, cx: float, cy: float) -> PlaneCut:
    """The edges of ``triangles`` (vertex numbers, (m, 3)) whose ends lie on either side of the
    plane z = ``level`` in the ``rest`` positions (a vertex exactly on it counts as above)."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    above = rest[:, 2] >= level
    cross = edges[above[edges[:, 0]] != above[edges[:, 1]]]
    a, b = cross[:, 0], cross[:, 1]
    t = (level - rest[a, 2]) / (rest[b, 2] - rest[a, 2])
    cut = PlaneCut(a, b, t)
    order = ring_order(cut.points(rest)[:, :2], cx, cy)
    return PlaneCut(a[order], b[order], t[order])


def ring_order(points_xy: np.ndarray, cx: float, cy: float) -> np.ndarray:
    """Indices that order the rest-state points of a pore section by their angle about (cx, cy)."""
    return np.argsort(np.arctan2(points_xy[:, 1] - cy, points_xy[:, 0] - cx))


def smooth_curve(points_xy: np.ndarray, angles: np.ndarray, samples: int = 720) -> np.ndarray:
    """The closed curve through ``points_xy`` taken at the parameters ``angles`` (the points'
    angles about the axis at rest): x and y as least-squares Fourier series of the angle with as
    many harmonics as the points carry (at most 8), sampled at ``samples`` angles. A circle or an
    ellipse is reproduced exactly; a polygon of the points would cut every lobe by its chords (3 %
    of the width for the 13 points of a coarse mesh)."""
    k = max(1, min(8, (len(angles) - 1) // 2))

    def basis(s: np.ndarray) -> np.ndarray:
        m = np.arange(1, k + 1)
        return np.hstack([np.ones((len(s), 1)), np.cos(np.outer(s, m)), np.sin(np.outer(s, m))])

    coef, *_ = np.linalg.lstsq(basis(angles), points_xy, rcond=None)
    return basis(np.linspace(-np.pi, np.pi, samples, endpoint=False)) @ coef


def section(polygon_xy: np.ndarray, cx: float, cy: float) -> PoreSection:
    """Widths of the closed polygon ``polygon_xy`` (vertices in order) about the axis (cx, cy)."""
    theta = np.linspace(0.0, np.pi, DIRECTIONS, endpoint=False)
    e = np.stack([np.cos(theta), np.sin(theta)])  # (2, DIRECTIONS)
    proj = polygon_xy @ e
    widths = proj.max(axis=0) - proj.min(axis=0)
    a = polygon_xy
    b = np.roll(polygon_xy, -1, axis=0)
    c = np.array([cx, cy])
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", c - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0
    )
    nearest = a + t[:, None] * ab
    r_min = float(np.linalg.norm(nearest - c, axis=1).min())
    return PoreSection(float(widths.min()), float(widths.max()), 2.0 * r_min)


def contact_onset(pressures_kpa: np.ndarray, inscribed_mm: np.ndarray, diameter_mm: float) -> float | None:
    """The pressure (kPa) at which the inscribed width first falls to ``diameter_mm``, linear
    between the two states that bracket it; None if it never does on the path."""
    below = np.flatnonzero(inscribed_mm <= diameter_mm)
    if len(below) == 0:
        return None
    k = int(below[0])
    if k == 0:
        return float(pressures_kpa[0])
    w0, w1 = inscribed_mm[k - 1], inscribed_mm[k]
    f = (w0 - diameter_mm) / (w0 - w1) if w0 != w1 else 1.0
    return float(pressures_kpa[k - 1] + f * (pressures_kpa[k] - pressures_kpa[k - 1]))
