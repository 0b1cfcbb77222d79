"""Linear buckling of one SPoNGe unit cell: a cylindrical shell squeezed by the cavity pressure and
stretched by the plates.

Derivation (our own wording; the paper's Supplementary S5 follows ref. 37 of the paper)
--------------------------------------------------------------------------------------
One unit cell is a cylinder of mid-surface radius ``R``, clear length ``L`` and wall ``h``
standing in a square cell of side ``d``. The cavity pressure ``p`` acts

* radially inwards on the cylinder: the membrane pre-stress is a hoop force
  ``N_theta = -p * R`` per unit length (compression), and
* on the plate area the cell carries outside the pore, ``d^2 - pi R^2``; the plates pass that
  force to the cylinder as axial tension ``N_x = p (d^2 - pi R^2) / (2 pi R)``.

Both pre-stresses grow in proportion to ``p``, so buckling is the linear eigenproblem
``(K + p G) q = 0``. We write it with the energy method for one Fourier mode with ``m`` axial
half-waves and ``n`` circumferential waves, simply supported ends (w = v = 0, free axial
displacement: the classical boundary conditions of the closed-form solutions)::

    u = A cos(k x) cos(n theta),  v = B sin(k x) sin(n theta),  w = C sin(k x) cos(n theta),
    k = m pi / L,

``u`` axial, ``v`` circumferential and ``w`` radial (outwards). Inserting the mode into the
second variation of the total potential gives 3 x 3 matrices; the smallest positive eigenvalue
over (m, n) is the critical pressure and (m, n) the buckled mode.

Two shell theories are offered:

``donnell``
    Donnell's shallow-shell kinematics (curvature changes from ``w`` alone, rotations
    ``-w_x`` and ``-w_theta/R``) with the pressure treated as a dead hoop pre-stress. It gives
    the textbook closed form
    ``p = [D (k'^2 + n^2)^2 / R^2 + E h k'^4 / (k'^2 + n^2)^2] / (R n^2 - alpha k'^2)``,
    ``k' = k R``, ``alpha = (d^2 - pi R^2) / (2 pi R)``; a long tube tends to ``n^2 D / R^3``.
    This is the model type the paper used.

``sanders``
    Sanders-Koiter kinematics (the curvature and twist changes keep the ``v`` and ``u`` terms,
    rotations ``(v - w_theta)/R`` and the in-plane rotation enter the geometric stiffness) and
    the pressure as a follower load: its load-stiffness term is the second variation of
    ``p * V`` with ``V`` the pore volume,
    ``V2 = 1/2 int (w^2 + v^2 + 2 w v_theta + 2 R w u_x + R u_x v_theta - R u_theta v_x)``.
    A long tube tends to the ring limit ``(n^2 - 1) D / R^3``. It is more accurate for n = 2,
    where Donnell's shallow-shell assumption is worst.

Limits of validity: a thin, linearly elastic shell (h/R up to about 0.3), small pre-buckling
rotations, the plates' bending ignored (they only transmit the axial force). The last point is
why the model cannot say how neighbouring cells align (diamond versus alternating ellipses);
that is the FE model's job. See ``docs/analytical.md`` for how each variant compares with the
published measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sponge_fab.choices import MODELS as _MODELS

MODELS = _MODELS  # the shell theories (names in sponge_fab.choices, read by the CLI without numpy)
N_RANGE = (2, 16)  # circumferential wave numbers searched
M_MAX = 6  # axial half-waves searched


@dataclass(frozen=True)
class Buckling:
    """Critical state of one cell: pressure in MPa, circumferential waves n, axial half-waves m."""

    pcr_mpa: float
    n: int
    m: int

    @property
    def pcr_kpa(self) -> float:
        """Critical pressure in kPa."""
        return self.pcr_mpa * 1000.0


def axial_load_factor(R: float, d: float) -> float:
    """Axial tension per unit circumference per unit cavity pressure, mm: (d^2 - pi R^2)/(2 pi R)."""
    return (d * d - math.pi * R * R) / (2.0 * math.pi * R)


def _coef(x) -> np.ndarray:
    """A coefficient (scalar, or an array of design parameters) shaped to scale (..., 3, 3) matrices."""
    return np.asarray(x, dtype=float)[..., None, None]


def _matrices(
    R: float,
    L: float,
    h: float,
    E: float,
    nu: float,
    alpha: float,
    n: np.ndarray,
    m: np.ndarray,
    model: str,
) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness S and load matrix G (per unit pressure) for each (m, n), shapes (..., 3, 3).

    ``R, L, h, E, alpha`` may be arrays that broadcast against ``n`` and ``m`` (many designs at once).

    The pencil is ``S q = p (-G) q``; a common factor pi L R / 4 is dropped from both.
    """
    n = n.astype(float)
    k = m * math.pi / L
    z = np.zeros_like(n * k)
    one = np.ones_like(z)
    cm = _coef(E * h / (1.0 - nu * nu))
    D = _coef(E * h**3 / (12.0 * (1.0 - nu * nu)))
    Rc, alpha_c = _coef(R), _coef(alpha)

    def vec(a, b, c):
        return np.stack(np.broadcast_arrays(a, b, c), axis=-1)

    def outer(a, b=None):
        b = a if b is None else b
        return a[..., :, None] * b[..., None, :]

    ex = vec(-k * one, z, z)
    et = vec(z, n / R, one / R)
    g = vec(-n / R, k * one, z)
    kx = vec(z, z, k * k * one)
    if model == "sanders":
        kt = vec(z, n / R**2, n * n / R**2)
        kxt = vec(n / (4 * R**2), 3 * k / (4 * R) * one, n * k / R)
    elif model == "donnell":
        kt = vec(z, z, n * n / R**2)
        kxt = vec(z, z, n * k / R)
    else:
        raise ValueError(f"model = {model!r}: must be one of {', '.join(MODELS)}")
    S = cm * (outer(ex) + outer(et) + nu * (outer(ex, et) + outer(et, ex)) + 0.5 * (1 - nu) * outer(g))
    S = S + D * (outer(kx) + outer(kt) + nu * (outer(kx, kt) + outer(kt, kx)) + 2 * (1 - nu) * outer(kxt))

    phx = vec(z, z, -k * one)  # rotation about the circumferential axis
    if model == "sanders":
        pht = vec(z, one / R, n / R)  # rotation about the axial direction
        phn = vec(n / (2 * R), 0.5 * k * one, z)  # in-plane rotation about the normal
        G = alpha_c * (outer(phx) + outer(phn)) - Rc * (outer(pht) + outer(phn))
        # follower pressure: second variation of p * (pore volume), divided by R
        vol = np.zeros_like(G)
        vol[..., 1, 1] = 1.0
        vol[..., 2, 2] = 1.0
        vol[..., 1, 2] = vol[..., 2, 1] = n
        vol[..., 0, 2] = vol[..., 2, 0] = -R * k
        G = G + vol / Rc
    else:
        pht = vec(z, z, n / R)
        G = alpha_c * outer(phx) - Rc * outer(pht)
    return S, G


def mode_pressures(
    R: float,
    L: float,
    h: float,
    d: float,
    E: float,
    nu: float,
    n,
    m,
    model: str = "sanders",
    axial: bool = True,
) -> np.ndarray:
    """Buckling pressure (MPa) of the modes (m, n) (broadcast arrays); ``inf`` where none.

    ``axial=False`` drops the plates' tension (a tube under lateral pressure only).
    """
    n_arr, m_arr = np.broadcast_arrays(np.asarray(n), np.asarray(m))
    alpha = axial_load_factor(R, d) if axial else 0.0
    S, G = _matrices(R, L, h, E, nu, alpha, n_arr, m_arr, model)
    mu = largest_pencil_eigenvalue(S, -G)
    with np.errstate(divide="ignore"):
        return np.where(mu > 0, 1.0 / np.where(mu > 0, mu, 1.0), np.inf)


def largest_pencil_eigenvalue(S: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Largest ``mu`` of ``M q = mu S q`` for stacks (..., 3, 3) of symmetric ``M`` and positive
    definite ``S``, in closed form, element by element: ``S = C C'`` (Cholesky), ``W = C^-1``,
    ``A = W M W'`` and the largest eigenvalue of the symmetric 3 x 3 ``A`` by the trigonometric
    formula (O. K. Smith, Comm. ACM 4 (1961) 168). numpy's batched cholesky / inv / matmul /
    eigvalsh took 2.5 s for the build's 720,000 modes (1000 tolerance samples x 8 cells x 90
    modes), most of it in per-matrix overhead; this is the same arithmetic on whole arrays.
    Accuracy: 1e-10 of the eigenvalues' size on random pencils; near a double largest eigenvalue
    the arccos loses half the digits (2e-8 relative)."""
    shape = np.broadcast_shapes(S.shape, M.shape)[:-2]
    # each entry as one contiguous array (strided views of the stacks are several times slower)
    s = np.ascontiguousarray(np.broadcast_to(S, (*shape, 3, 3)).reshape(-1, 9).T).reshape(3, 3, -1)
    M = np.ascontiguousarray(np.broadcast_to(M, (*shape, 3, 3)).reshape(-1, 9).T).reshape(3, 3, -1)
    with np.errstate(invalid="ignore", divide="ignore"):  # a bad pivot is reported below
        c11 = np.sqrt(s[0, 0])
        c21, c31 = s[1, 0] / c11, s[2, 0] / c11
        c22 = np.sqrt(s[1, 1] - c21 * c21)
        c32 = (s[2, 1] - c31 * c21) / c22
        c33 = np.sqrt(s[2, 2] - c31 * c31 - c32 * c32)
    if not (np.all(c11 > 0) and np.all(c22 > 0) and np.all(c33 > 0)):  # NaN too
        # numpy's cholesky raised here; NaN would otherwise read as "no mode buckles" (p = inf)
        raise np.linalg.LinAlgError("the shell stiffness of a mode is not positive definite")
    w11, w22, w33 = 1.0 / c11, 1.0 / c22, 1.0 / c33
    w21 = -c21 * w11 * w22
    w32 = -c32 * w22 * w33
    w31 = -(c31 * w11 + c32 * w21) * w33
    m = [[M[i, j] for j in range(3)] for i in range(3)]
    rows = ((w11, None, None), (w21, w22, None), (w31, w32, w33))

    def row_times_m(r):  # the row vector r W-row times M
        return [sum(r[k] * m[k][j] for k in range(3) if r[k] is not None) for j in range(3)]

    def dot(t, r):
        return sum(t[k] * r[k] for k in range(3) if r[k] is not None)

    t = [row_times_m(r) for r in rows]
    a11, a12, a13 = dot(t[0], rows[0]), dot(t[0], rows[1]), dot(t[0], rows[2])
    a22, a23, a33 = dot(t[1], rows[1]), dot(t[1], rows[2]), dot(t[2], rows[2])
    q = (a11 + a22 + a33) / 3.0
    p1 = a12 * a12 + a13 * a13 + a23 * a23
    b11, b22, b33 = a11 - q, a22 - q, a33 - q
    p = np.sqrt((b11 * b11 + b22 * b22 + b33 * b33 + 2.0 * p1) / 6.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = b11 * (b22 * b33 - a23 * a23) - a12 * (a12 * b33 - a23 * a13) + a13 * (a12 * a23 - b22 * a13)
        r = np.clip(np.where(p > 0, det / (2.0 * p**3), 0.0), -1.0, 1.0)
    return (q + 2.0 * p * np.cos(np.arccos(r) / 3.0)).reshape(shape)


@lru_cache(maxsize=4096)
def critical_pressure(
    R: float,
    L: float,
    h: float,
    d: float,
    E: float,
    nu: float,
    model: str = "sanders",
    axial: bool = True,
) -> Buckling:
    """Lowest buckling pressure over m = 1..M_MAX, n = 2..16, as :class:`Buckling` (MPa)."""
    ns = np.arange(N_RANGE[0], N_RANGE[1] + 1)
    ms = np.arange(1, M_MAX + 1)
    nn, mm = np.meshgrid(ns, ms, indexing="ij")
    p = mode_pressures(R, L, h, d, E, nu, nn, mm, model, axial)
    i, j = np.unravel_index(np.argmin(p), p.shape)
    if not np.isfinite(p[i, j]):
        raise ValueError("no buckling mode under this load: the axial tension stabilises every mode")
    return Buckling(float(p[i, j]), int(ns[i]), int(ms[j]))


def critical_pressures(
    R,
    L,
    h,
    d,
    E,
    nu: float,
    model: str = "sanders",
    chunk: int = 100,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`critical_pressure` of many cells at once: 1-D arrays (broadcast) of R, L, h, d, E in,
    arrays of pcr (MPa), n and m out (``inf``, 0, 0 where no mode buckles). ``chunk`` cells are
    solved at a time: 100 keeps the temporaries (100 x 90 modes of 3 x 3) in cache; 2000 took
    2.5x as long for the build's 1000 tolerance samples (1.2 against 0.45 s)."""
    R, L, h, d, E = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=float)) for x in (R, L, h, d, E)))
    ns = np.arange(N_RANGE[0], N_RANGE[1] + 1)
    ms = np.arange(1, M_MAX + 1)
    nn, mm = np.meshgrid(ns, ms, indexing="ij")
    pcr, n_out, m_out = np.empty(R.size), np.zeros(R.size, int), np.zeros(R.size, int)
    for s in range(0, R.size, chunk):
        sl = slice(s, s + chunk)
        col = [x[sl, None, None] for x in (R, L, h, d, E)]
        p = mode_pressures(col[0], col[1], col[2], col[3], col[4], nu, nn, mm, model).reshape(len(col[0]), -1)
        k = np.argmin(p, axis=1)
        pcr[sl] = p[np.arange(len(k)), k]
        i, j = np.unravel_index(k, nn.shape)
        ok = np.isfinite(pcr[sl])
        n_out[sl], m_out[sl] = np.where(ok, ns[i], 0), np.where(ok, ms[j], 0)
    return pcr, n_out, m_out


def donnell_closed_form(
    R: float,
    L: float,
    h: float,
    d: float,
    E: float,
    nu: float,
    n: int,
    m: int = 1,
    axial: bool = True,
) -> float:
    """Textbook Donnell buckling pressure (MPa) of mode (m, n); independent of the matrices above."""
    D = E * h**3 / (12.0 * (1.0 - nu * nu))
    lam = m * math.pi * R / L
    alpha = axial_load_factor(R, d) if axial else 0.0
    s = lam * lam + n * n
    den = R * n * n - alpha * lam * lam
    if den <= 0:
        return math.inf
    return (D * s * s / R**2 + E * h * lam**4 / (s * s)) / den


def ring_limit(R: float, h: float, E: float, nu: float, n: int, model: str) -> float:
    """Long-tube limit (MPa): (n^2 - 1) D / R^3 (sanders, follower) or n^2 D / R^3 (donnell)."""
    D = E * h**3 / (12.0 * (1.0 - nu * nu))
    return ((n * n - 1) if model == "sanders" else n * n) * D / R**3
