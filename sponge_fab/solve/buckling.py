"""Linear buckling: pre-buckling state under unit cavity pressure, then buckling pressures of the
pencil ``(K0, A)`` with ``A = KG - d2V``: ``(K0 + p A) phi = 0``.

The forms are assembled **once per mesh** (:func:`assemble_forms`): the condensed stiffness K0,
the load stiffness A (displacement dofs only, never condensed) and the pre-buckling state. Every
spectral window is then a shift-invert Lanczos run (ARPACK ``eigsh`` in ``buckling`` mode, K0's
inner product) around its own shift ``s``: the operator ``(K0 + s A)^-1 K0`` has eigenvalues
``p / (p - s)``, largest in magnitude for the pressures nearest ``s``. ``K0 + s A`` is built by
adding the two assembled matrices (no re-assembly) and factorised with NGSolve's sparse LDL^T
(the probe measured it ~500x faster than scipy's splu); factorisations are kept per shift.
Pressures below the shift show up as negative ``p / (p - s)``: :func:`modes_below` looks for them.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from sponge_fab.errors import StageError
from sponge_fab.solve.shell import ShellSpace, load_stiffness, pressure_load, stiffness

EIG_TOL = 1e-6  # ARPACK relative tolerance on p / (p - s)
# A Ritz value of (K0 + s A)^-1 K0 below this proves a buckling pressure under the shift (p = 0.01 s
# gives -0.0101); values nearer zero are left to rounding.
BELOW_SHIFT = -0.01
# BLAS threads for factorisations, solves and ARPACK (see the module docstring); SPONGE_BLAS_THREADS
# overrides it.
BLAS_THREADS = int(os.environ.get("SPONGE_BLAS_THREADS", "1"))


@dataclass
class Forms:
    """The assembled forms of one mesh on its free dofs ``idx``: K0 (condensed, symmetric), A
    (symmetrised), the pre-buckling state ``u0`` (unit pressure) and timings (s)."""

    space: ShellSpace
    free: ngs.BitArray
    idx: np.ndarray
    K: sp.csr_matrix
    A: sp.csr_matrix
    prebuckling: ngs.GridFunction
    follower: bool
    seconds: dict[str, float] = field(default_factory=dict)
    _factors: dict[float, Factor] = field(default_factory=dict)

    @property
    def ndof(self) -> int:
        return len(self.idx)

    def factor(self, shift_mpa: float) -> Factor:
        """The factorised ``K0 + shift A`` (kept, so windows with the same shift share it)."""
        if shift_mpa not in self._factors:
            t0 = time.perf_counter()
            with threadpool_limits(BLAS_THREADS):
                self._factors[shift_mpa] = Factor(self, shift_mpa)
            self.seconds["factorise"] = self.seconds.get("factorise", 0.0) + time.perf_counter() - t0
        return self._factors[shift_mpa]

    def release(self) -> None:
        """Drop the kept factorisations (their memory) once no further window will be solved."""
        self._factors.clear()

    def full(self, vec: np.ndarray) -> np.ndarray:
        """A free-dof vector as a full coefficient vector of the compound space."""
        out = np.zeros(self.space.fes.ndof)
        out[self.idx] = vec
        return out


class Factor:
    """``K0 + s A`` on the free dofs, factorised by NGSolve (LDL^T), applied to numpy vectors."""

    def __init__(self, forms: Forms, shift_mpa: float) -> None:
        n = forms.space.fes.ndof
        ks = (forms.K + shift_mpa * forms.A).tocoo()
        low = ks.row >= ks.col
        rows, cols = forms.idx[ks.row[low]], forms.idx[ks.col[low]]
        mat = ngs.la.SparseMatrixd.CreateFromCOO(rows, cols, ks.data[low], n, n)
        self.shift_mpa = shift_mpa
        self._idx = forms.idx
        self._inv = mat.Inverse(forms.free, inverse="sparsecholesky")
        self._x = ngs.la.BaseVector(n)
        self._y = self._x.CreateVector()
        self._x[:] = 0.0

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x = self._x.FV().NumPy()
        x[self._idx] = rhs.ravel()
        self._y.data = self._inv * self._x
        return self._y.FV().NumPy()[self._idx].copy()

    def operator(self) -> sla.LinearOperator:
        n = len(self._idx)
        return sla.LinearOperator((n, n), matvec=self.solve, dtype=float)


def assemble_forms(
    space: ShellSpace,
    sign: float = 1.0,
    follower: bool = True,
    spring: tuple[str, float] | None = None,
    extra_fixed: list[int] | None = None,
) -> Forms:
    """Assemble K0, solve the pre-buckling state under unit pressure and assemble A, once.

    ``sign`` makes ``sign * normal`` the cavity's outward normal; ``extra_fixed`` lists dofs to
    clamp in addition to the space's Dirichlet dofs (rigid-body supports of a periodic cell);
    ``follower=False`` drops the load-stiffness term (a pressure that keeps its direction).
    """
    from sponge_fab import progress

    times: dict[str, float] = {}
    free = ngs.BitArray(space.free)
    for dof in extra_fixed or []:
        free[dof] = False
    n = space.fes.ndof
    idx = np.flatnonzero(np.array([free[i] for i in range(len(free))], dtype=bool))
    with progress.step(f"assemble stiffness K0 ({len(idx)} dofs)"), ngs.TaskManager():
        t0 = time.perf_counter()
        a = stiffness(space, spring)
        times["assemble_K0"] = time.perf_counter() - t0
    with progress.step("pre-buckling state (factorise K0, solve)"), threadpool_limits(BLAS_THREADS):
        t0 = time.perf_counter()
        inv = a.mat.Inverse(free, inverse="sparsecholesky")
        f = pressure_load(space, sign)
        gf0 = ngs.GridFunction(space.fes)
        gf0.vec.data = inv * f.vec
        del inv
        times["prebuckling"] = time.perf_counter() - t0
    with progress.step("assemble load stiffness KG - d2V"), ngs.TaskManager():
        t0 = time.perf_counter()
        b = load_stiffness(space, gf0.components[0], sign, follower)
        times["assemble_KG"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    K = _free_block(a.mat, idx, n)
    A = _free_block(b.mat, idx, n)
    A = (0.5 * (A + A.T)).tocsr()
    del a, b
    times["to_scipy"] = time.perf_counter() - t0
    return Forms(space, free, idx, K, A, gf0, follower, times)


def _free_block(mat, idx: np.ndarray, n: int) -> sp.csr_matrix:
    rows, cols, vals = mat.COO()
    rows, cols, vals = np.asarray(rows), np.asarray(cols), np.asarray(vals)
    m = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    if mat.__class__.__name__.startswith("SparseMatrixSymmetric") and not np.any(rows < cols):
        m = m + sp.tril(m, -1).T  # one triangle stored
    return m[idx][:, idx].tocsr()


def window(
    forms: Forms,
    shift_mpa: float,
    k: int,
    tol: float = EIG_TOL,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` buckling pressures (MPa, ascending) nearest ``shift_mpa`` and their free-dof
    vectors (columns). Raises StageError if ARPACK does not converge."""
    fac = forms.factor(shift_mpa)
    nf = forms.ndof
    k = min(k, nf - 2)
    try:
        with threadpool_limits(BLAS_THREADS):
            lam, vecs = sla.eigsh(
                forms.K,
                k=k,
                M=-forms.A,
                sigma=shift_mpa,
                mode="buckling",
                OPinv=fac.operator(),
                which="LM",
                tol=tol,
                ncv=min(max(2 * k + 1, 20), nf - 1),
                v0=np.random.default_rng(0).standard_normal(nf),  # same design, same modes
            )
    except sla.ArpackNoConvergence as exc:
        raise StageError(f"FE eigen-solver did not converge ({exc})") from None
    order = np.argsort(lam)
    return lam[order], vecs[:, order]


# Lanczos steps of the check below: a pressure under the shift is a well separated negative end
# of the spectrum of (K0 + s A)^-1 K0, found in a few steps.
CHECK_STEPS = 16


def modes_below(forms: Forms, shift_mpa: float, steps: int = CHECK_STEPS) -> float | None:
    """A buckling pressure (MPa) in (0, shift), or None if the check finds none.

    With ``K0 + s A`` factorised, a pressure p below s gives a negative eigenvalue ``p / (p - s)``
    of ``(K0 + s A)^-1 K0``, while every p above s gives one above 1 (and every negative p one in
    (0, 1)). A short Lanczos run in K0's inner product (full reorthogonalisation) gives Ritz
    values that never lie below the smallest eigenvalue, so a negative Ritz value proves a
    pressure below the shift; the pressure returned is that Ritz value's (an estimate, near the
    highest pressure under the shift). No negative Ritz value after ``steps`` steps: none found.
    """
    fac = forms.factor(shift_mpa)
    with threadpool_limits(BLAS_THREADS):
        return _negative_ritz(fac, forms.K, forms.ndof, shift_mpa, steps)


def _negative_ritz(fac: Factor, K: sp.csr_matrix, nf: int, shift_mpa: float, steps: int) -> float | None:
    q = np.random.default_rng(1).standard_normal(nf)
    kq = K @ q
    q, kq = q / np.sqrt(q @ kq), kq / np.sqrt(q @ kq)
    Q, KQ, alpha, beta = [q], [kq], [], []
    for _ in range(min(steps, nf - 1)):
        w = fac.solve(KQ[-1])
        alpha.append(float(w @ KQ[-1]))
        for _ in range(2):  # full reorthogonalisation, twice is enough
            w -= np.column_stack(Q) @ (np.column_stack(KQ).T @ w)
        kw = K @ w
        b = float(np.sqrt(max(w @ kw, 0.0)))
        if b < 1e-12:
            break
        beta.append(b)
        Q.append(w / b)
        KQ.append(kw / b)
    m = len(alpha)
    T = np.diag(alpha) + np.diag(beta[: m - 1], 1) + np.diag(beta[: m - 1], -1)
    theta = float(np.linalg.eigvalsh(T)[0])
    if theta < BELOW_SHIFT:
        return shift_mpa * theta / (theta - 1.0)
    return None


class ShiftTooHigh(StageError):
    """Buckling pressures keep appearing below the Lanczos shift of the first window."""


# When a pressure is found below the shift, the shift is moved below it (this fraction of it) and
# checked again, at most MAX_SHIFT_MOVES times.
SHIFT_BELOW = 0.8
MAX_SHIFT_MOVES = 4


def checked_shift(forms: Forms, shift_mpa: float) -> float:
    """A shift (MPa) with no buckling pressure below it (:func:`modes_below`), starting from
    ``shift_mpa`` and moving below every pressure found; a window there holds mode 1."""
    from sponge_fab import progress

    for _ in range(MAX_SHIFT_MOVES + 1):
        with progress.step(f"check: no buckling pressure below {1000 * shift_mpa:.3f} kPa"):
            below = modes_below(forms, shift_mpa)
        if below is None:
            return shift_mpa
        shift_mpa = SHIFT_BELOW * below
    raise ShiftTooHigh(
        f"FE: buckling pressures keep appearing below the Lanczos shift (last {1000 * shift_mpa:.4g} kPa)"
    )
