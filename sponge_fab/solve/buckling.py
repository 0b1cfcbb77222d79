"""Linear buckling: pre-buckling state under unit cavity pressure, then the lowest buckling
pressures of the pencil ``(K0, -(KG - d2V))``.

The generalized eigenproblem ``-A phi = mu K0 phi`` (``mu = 1/p``) is solved with ARPACK
(``scipy.sparse.linalg.eigsh``, largest algebraic ``mu``) in K0's inner product; K0 is factorised
once with NGSolve's sparse Cholesky and wrapped as a scipy LinearOperator (the probe measured it
~500x faster than scipy's splu). Only the condensed K0 is used: KG and d2V act on the
displacement, which is never condensed.
"""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass, field

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from sponge_fab.errors import StageError
from sponge_fab.solve.shell import ShellSpace, load_stiffness, pressure_load, stiffness

EIG_TOL = 1e-6  # ARPACK relative tolerance on mu = 1/p
# The eigen-solver's operator calls are many small solves: threads only add overhead on a shared
# 2-core machine (measured 33 ms vs 97 ms per K_s solve at 16k dofs under load).
EIG_THREADS = os.environ.get("SPONGE_EIG_THREADS", "0") == "1"


@dataclass
class BucklingSolution:
    """Buckling pressures (MPa, ascending), mode vectors (full-space GridFunction vectors),
    the pre-buckling GridFunction and timings (s)."""

    space: ShellSpace
    pcr_mpa: np.ndarray
    modes: list[np.ndarray]
    prebuckling: ngs.GridFunction
    ndof: int
    seconds: dict[str, float] = field(default_factory=dict)

    def mode_gf(self, k: int) -> ngs.GridFunction:
        """Mode ``k`` as a GridFunction of the compound space (component 0 is u)."""
        gf = ngs.GridFunction(self.space.fes)
        gf.vec.FV().NumPy()[:] = self.modes[k]
        return gf


def solve_buckling(
    space: ShellSpace, n_modes: int = 8, sign: float = 1.0, follower: bool = True,
    spring: tuple[str, float] | None = None, extra_fixed: list[int] | None = None,
    shift_mpa: float = 0.0,
) -> BucklingSolution:
    """Lowest ``n_modes`` buckling pressures (MPa) and modes of the shell under cavity pressure.

    ``sign`` makes ``sign * normal`` the cavity's outward normal; ``extra_fixed`` lists dofs to
    clamp in addition to the space's Dirichlet dofs (rigid-body supports of a periodic cell).
    ``shift_mpa`` (a pressure safely below the first buckling pressure, e.g. half the analytical
    estimate) makes Lanczos work with ``K_s = K0 + s A``: ``-A phi = nu K_s phi``,
    ``p = s + 1/nu``, which separates the clustered lowest modes far better. ``K_s`` is positive
    definite only if no buckling pressure lies below ``s``: choose it well below the expected pcr.
    """
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    free = ngs.BitArray(space.free)
    for dof in extra_fixed or []:
        free[dof] = False
    with ngs.TaskManager():
        a = stiffness(space, spring)
        times["assemble_K0"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        inv = a.mat.Inverse(free, inverse="sparsecholesky")
        times["factorise"] = time.perf_counter() - t1
        f = pressure_load(space, sign)
        gf0 = ngs.GridFunction(space.fes)
        gf0.vec.data = inv * f.vec
        t2 = time.perf_counter()
        b = load_stiffness(space, gf0.components[0], sign, follower)
        a0, inv0 = a, inv  # the unshifted K0, kept for the check of the shift
        if shift_mpa > 0:
            a = stiffness(space, spring, (shift_mpa, gf0.components[0], sign, follower))
            inv = a.mat.Inverse(free, inverse="sparsecholesky")
        times["assemble_KG"] = time.perf_counter() - t2
    idx = np.flatnonzero(np.array([free[i] for i in range(len(free))], dtype=bool))
    rows, cols, vals = b.mat.COO()
    A = sp.csr_matrix(
        (np.asarray(vals), (np.asarray(rows), np.asarray(cols))), shape=(space.fes.ndof,) * 2
    )[idx][:, idx]
    A = 0.5 * (A + A.T)
    x_ng, y_ng = gf0.vec.CreateVector(), gf0.vec.CreateVector()

    def apply(op, xv: np.ndarray) -> np.ndarray:
        x_ng.FV().NumPy()[:] = 0.0
        x_ng.FV().NumPy()[idx] = xv.ravel()
        y_ng.data = op * x_ng
        return y_ng.FV().NumPy()[idx].copy()

    nf = len(idx)
    K_op = sla.LinearOperator((nf, nf), matvec=lambda xv: apply(a.mat, xv), dtype=float)
    Kinv_op = sla.LinearOperator((nf, nf), matvec=lambda xv: apply(inv, xv), dtype=float)
    t3 = time.perf_counter()
    try:
        with ngs.TaskManager() if EIG_THREADS else contextlib.nullcontext():
            mu, vecs = sla.eigsh(
                sla.aslinearoperator(-A), k=n_modes, M=K_op, Minv=Kinv_op, which="LA", tol=EIG_TOL,
                ncv=min(max(3 * n_modes, 40), nf - 1),
                v0=np.random.default_rng(0).standard_normal(nf),  # same design, same modes
            )
    except sla.ArpackNoConvergence as exc:
        raise StageError(f"FE eigen-solver did not converge ({exc})") from None
    t4 = time.perf_counter()
    if shift_mpa > 0:
        K0_op = sla.LinearOperator((nf, nf), matvec=lambda xv: apply(a0.mat, xv), dtype=float)
        K0inv_op = sla.LinearOperator((nf, nf), matvec=lambda xv: apply(inv0, xv), dtype=float)
        _check_shift(A, K0_op, K0inv_op, shift_mpa, float(np.max(mu)), nf)
    times["shift_check"] = time.perf_counter() - t4
    times["eigen"] = t4 - t3
    order = np.argsort(-mu)
    mu, vecs = mu[order], vecs[:, order]
    if shift_mpa > 0:
        mu = np.where(mu > 0, 1.0 / (shift_mpa + 1.0 / np.where(mu > 0, mu, 1.0)), -1.0)
    if mu[0] <= 0:
        raise StageError("FE: no positive buckling pressure found (the structure does not buckle "
                         "under inflation in the computed modes)")
    keep = mu > 0
    modes = []
    for k in np.flatnonzero(keep):
        full = np.zeros(space.fes.ndof)
        full[idx] = vecs[:, k]
        modes.append(full)
    times["total"] = time.perf_counter() - t0
    return BucklingSolution(space, 1.0 / mu[keep], modes, gf0, nf, times)


# The unshifted check may converge to the lowest mode only approximately (from above).
SHIFT_CHECK_TOL = 0.98


class ShiftTooHigh(StageError):
    """A buckling pressure lies below the Lanczos shift: the shifted solve would have missed it."""


def _check_shift(A, K0_op, K0inv_op, shift_mpa: float, nu_max: float, nf: int) -> None:
    """The shifted solve is only right if no buckling pressure lies below the shift (K_s is then
    positive definite). Check it on the unshifted pencil: its largest ``mu = 1/p`` is the lowest
    positive buckling pressure, which must not lie below the shifted solve's lowest one."""
    p_shifted = shift_mpa + 1.0 / nu_max if nu_max > 0 else np.inf
    mu0 = sla.eigsh(sla.aslinearoperator(-A), k=1, M=K0_op, Minv=K0inv_op, which="LA", tol=1e-2,
                    ncv=min(20, nf - 1), v0=np.random.default_rng(1).standard_normal(nf))[0][0]
    if mu0 > 0 and 1.0 / mu0 < SHIFT_CHECK_TOL * min(p_shifted, shift_mpa * 1e6):
        raise ShiftTooHigh(f"FE: a buckling pressure ({1000 / mu0:.4g} kPa) lies below the "
                           f"Lanczos shift's lowest result ({1000 * p_shifted:.4g} kPa)")
