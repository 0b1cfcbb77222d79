"""Reading a buckling mode: per-cell Fourier lobe count, amplitude share and lobe orientation at
mid-height, and the global pattern of the array.

Values are taken at mesh vertices (exact nodal values of the displacement), never by point
evaluation on the curved surface. For each cylinder the radial displacement ``w`` of the vertices
in a band around mid-height is fitted by least squares with ``a_0 + sum_n a_n cos n theta +
b_n sin n theta`` (n <= N_MAX); the dominant lobe count is the n >= 2 of largest amplitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

N_MAX = 8
BAND = 0.2  # half-width of the mid-height band, as a fraction of the cylinder length
PARTICIPATION = 0.25  # a cell takes part in a mode if its amplitude is >= this x the largest
PATTERN_MAJORITY = 0.75  # fraction of participating cells that must agree on a pattern
LOCALIZED = 0.25  # a mode moving fewer than this fraction of the cells (of >= 4) is "localized"


@dataclass(frozen=True)
class CellMode:
    """One cell's share of a mode: lobes ``n``, radial amplitude (RMS, mode-normalised units),
    ``share`` of the mode's squared amplitude, lobe orientation (degrees, angle from +x of the
    first outward lobe, in [0, 360/n)), and the Fourier amplitudes ``spectrum[n]``."""

    row: int
    col: int
    n: int
    amplitude: float
    share: float
    orientation_deg: float
    spectrum: tuple[float, ...]
    coeffs: tuple[float, float]  # (a_n, b_n) of the dominant n


def vertex_displacement(vec: np.ndarray, n_scalar: int, n_vertices: int) -> np.ndarray:
    """(n_vertices, 3) nodal displacement from a VectorH1 coefficient vector (component-blocked)."""
    return np.stack([vec[k * n_scalar : k * n_scalar + n_vertices] for k in range(3)], axis=1)


def ring_fourier(
    points: np.ndarray, disp: np.ndarray, centre: tuple[float, float], z_mid: float, half_band: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Fourier fit of the radial displacement of ``points`` (vertices of one cylinder) within
    ``|z - z_mid| <= half_band``. Returns (n, a_n, b_n, rms of w) with n = 0..N_MAX."""
    sel = np.abs(points[:, 2] - z_mid) <= half_band
    p, u = points[sel], disp[sel]
    dx, dy = p[:, 0] - centre[0], p[:, 1] - centre[1]
    theta = np.arctan2(dy, dx)
    r = np.hypot(dx, dy)
    w = (u[:, 0] * dx + u[:, 1] * dy) / r
    ns = np.arange(N_MAX + 1)
    cols = [np.ones_like(theta)]
    for n in ns[1:]:
        cols += [np.cos(n * theta), np.sin(n * theta)]
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), w, rcond=None)
    a = np.concatenate([[coef[0]], coef[1::2]])
    b = np.concatenate([[0.0], coef[2::2]])
    return ns, a, b, float(np.sqrt(np.mean(w**2))) if len(w) else 0.0


def cell_modes(
    points: np.ndarray,
    disp: np.ndarray,
    cells: list[tuple[int, int, float, float, np.ndarray]],
    z_mid: float,
    length: float,
) -> list[CellMode]:
    """Per-cell reading of one mode. ``cells`` holds (row, col, x, y, vertex mask) per cylinder."""
    fits = []
    for row, col, cx, cy, mask in cells:
        ns, a, b, rms = ring_fourier(points[mask], disp[mask], (cx, cy), z_mid, BAND * length)
        amp = np.hypot(a, b)
        n = int(ns[2:][np.argmax(amp[2:])])
        fits.append((row, col, n, rms, amp, a[n], b[n]))
    total = sum(f[3] ** 2 for f in fits) or 1.0
    out = []
    for row, col, n, rms, amp, an, bn in fits:
        phase = math.degrees(math.atan2(bn, an)) / n  # w ~ cos(n (theta - phase))
        out.append(
            CellMode(
                row,
                col,
                n,
                rms,
                rms**2 / total,
                phase % (360.0 / n),
                tuple(float(v) for v in amp),
                (float(an), float(bn)),
            )
        )
    return out


def participating(cells: list[CellMode]) -> list[CellMode]:
    """Cells whose amplitude is at least PARTICIPATION times the largest."""
    top = max(c.amplitude for c in cells)
    return [c for c in cells if c.amplitude >= PARTICIPATION * top]


def lobes_of(cells: list[CellMode]) -> int:
    """A mode's lobe count: the n that carries the largest share of the mode among its
    participating cells."""
    shares: dict[int, float] = {}
    for c in participating(cells):
        shares[c.n] = shares.get(c.n, 0.0) + c.share
    return max(shares.items(), key=lambda kv: kv[1])[0]


def classify(cells: list[CellMode]) -> str:
    """Global pattern of a mode from its participating cells.

    ``three-lobe`` / ``n-lobe``: a PATTERN_MAJORITY of them buckle with the same n = 3 / n >= 4;
    for n = 2, ``diamond`` if the ellipses lie along the lattice diagonals (orientation within
    22.5 degrees of 45 or 135) and ``alternating-ellipses`` if along x and y, each with
    neighbouring cells mutually orthogonal; ``localized`` if fewer than LOCALIZED of the cells
    (arrays of 4 or more) take part; anything else is ``mixed``.
    """
    part = participating(cells)
    if len(cells) >= 4 and len(part) < LOCALIZED * len(cells):
        return "localized"
    counts: dict[int, int] = {}
    for c in part:
        counts[c.n] = counts.get(c.n, 0) + 1
    n, k = max(counts.items(), key=lambda kv: kv[1])
    if k < PATTERN_MAJORITY * len(part):
        return "mixed"
    if n == 3:
        return "three-lobe"
    if n >= 4:
        return "n-lobe"
    two = [c for c in part if c.n == 2]
    diagonal = [c for c in two if abs((c.orientation_deg % 90.0) - 45.0) < 22.5]
    axial = [c for c in two if c not in diagonal]
    for group, name in ((diagonal, "diamond"), (axial, "alternating-ellipses")):
        if len(group) >= PATTERN_MAJORITY * len(part) and _neighbours_orthogonal(group):
            return name
    return "mixed"


def _neighbours_orthogonal(cells: list[CellMode]) -> bool:
    """True if every pair of lattice neighbours in ``cells`` has orientations ~90 degrees apart."""
    by_pos = {(c.row, c.col): c for c in cells}
    pairs = ok = 0
    for (i, j), c in by_pos.items():
        for nb in ((i + 1, j), (i, j + 1)):
            other = by_pos.get(nb)
            if other is None:
                continue
            pairs += 1
            diff = abs(c.orientation_deg - other.orientation_deg) % 180.0
            ok += abs(diff - 90.0) < 30.0
    return pairs == 0 or ok >= PATTERN_MAJORITY * pairs
