"""Linear buckling: pre-buckling state under unit cavity pressure, then buckling pressures of the
pencil ``(K0, A)`` with ``A = KG - d2V``: ``(K0 + p A) phi = 0``.

The forms are assembled **once per mesh** (:func:`assemble_forms`): the condensed stiffness K0,
the load stiffness A (displacement dofs only, never condensed) and the pre-buckling state. Every
spectral window is then a shift-invert Lanczos run (ARPACK ``eigsh`` in ``buckling`` mode, K0's
inner product) around its own shift ``s``: the operator ``(K0 + s A)^-1 K0`` has eigenvalues
``p / (p - s)``, largest in magnitude for the pressures nearest ``s``. ``K0 + s A`` is built by
adding the two assembled matrices (no re-assembly); factorisations are kept per shift.

A window whose shift lies below every buckling pressure (the first window, holding mode 1, and the
refinement's) is factorised by CHOLMOD's Cholesky (through cvxopt): that factorisation exists only if
``K0 + s A`` is positive definite, i.e. only if no buckling pressure lies at or below ``s``, so it
is the proof that the window misses no lower mode (:func:`definite_shift` tries shifts downwards
until one factorises), and its solves are 2-3x faster than NGSolve's. A window above lower modes
(a stiffer group's) is indefinite and uses NGSolve's sparse LDL^T.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from sponge_fab.errors import StageError
from sponge_fab.solve.shell import ShellSpace, load_stiffness, pressure_load, stiffness

EIG_TOL = 1e-6  # ARPACK relative tolerance on p / (p - s)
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
    _factors: dict[float, Factor | Cholesky] = field(default_factory=dict)

    @property
    def ndof(self) -> int:
        return len(self.idx)

    def factor(self, shift_mpa: float) -> Factor | Cholesky:
        """The factorised ``K0 + shift A``: the Cholesky factor if :meth:`cholesky` made one at this
        shift, else an LDL^T factor (kept, so windows with the same shift share it)."""
        if shift_mpa not in self._factors:
            t0 = time.perf_counter()
            with threadpool_limits(BLAS_THREADS):
                self._factors[shift_mpa] = Factor(self, shift_mpa)
            self.seconds["factorise"] = self.seconds.get("factorise", 0.0) + time.perf_counter() - t0
        return self._factors[shift_mpa]

    def cholesky(self, shift_mpa: float) -> Cholesky:
        """The Cholesky factor of ``K0 + shift A`` (kept); raises :class:`NotDefinite` if a
        buckling pressure lies at or below the shift."""
        fac = self._factors.get(shift_mpa)
        if isinstance(fac, Cholesky):
            return fac
        t0 = time.perf_counter()
        try:
            with threadpool_limits(BLAS_THREADS):
                fac = Cholesky.shifted(self, shift_mpa)
        finally:
            self.seconds["factorise"] = self.seconds.get("factorise", 0.0) + time.perf_counter() - t0
        self._factors[shift_mpa] = fac
        return fac

    def release(self) -> None:
        """Drop the kept factorisations and the assembled matrices (their memory) once no further
        window will be solved on this mesh; the space and the pre-buckling state stay."""
        self._factors.clear()
        empty = sp.csr_matrix((self.ndof, self.ndof))
        self.K, self.A = empty, empty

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
        a, membrane = stiffness(space, spring)
        times["assemble_K0"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    K = _free_block(a.mat, idx, n) + _free_block(membrane, idx, n)  # see stiffness()
    del a, membrane
    times["to_scipy"] = time.perf_counter() - t0
    with progress.step("pre-buckling state (factorise K0, solve)"), threadpool_limits(BLAS_THREADS):
        t0 = time.perf_counter()
        try:
            k0 = Cholesky(K)
        except NotDefinite:
            raise StageError(
                "FE: the stiffness K0 is not positive definite: the supports do not hold the "
                "structure (a rigid motion is free)"
            ) from None
        f = pressure_load(space, sign)
        gf0 = ngs.GridFunction(space.fes)
        gf0.vec.FV().NumPy()[idx] = k0.solve(f.vec.FV().NumPy()[idx])  # the moments are not needed
        del k0
        times["prebuckling"] = time.perf_counter() - t0
    with progress.step("assemble load stiffness KG - d2V"), ngs.TaskManager():
        t0 = time.perf_counter()
        b = load_stiffness(space, gf0.components[0], sign, follower)
        times["assemble_KG"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    A = _free_block(b.mat, idx, n)  # symmetric: the form is (see load_stiffness)
    del b
    times["to_scipy"] += time.perf_counter() - t0
    return Forms(space, free, idx, K, A, gf0, follower, times)


def _free_block(mat, idx: np.ndarray, n: int) -> sp.csr_matrix:
    """The free-dof block ``mat[idx][:, idx]`` of an assembled NGSolve matrix (or a scipy CSR
    matrix), read from its CSR arrays in place (no COO copy) and filtered in one pass: the peak
    memory of the conversion is a few index arrays of the matrix's size, not several copies of the
    matrix."""
    # ``mat`` may cover the first dofs only (A and the membrane stiffness: the displacements)
    if sp.issparse(mat):
        vals, cols, rowptr, height = mat.data, mat.indices, mat.indptr, mat.shape[0]
    else:
        (vals, cols, rowptr), height = mat.CSR(), mat.height
    vals, cols = np.asarray(vals), np.asarray(cols)
    ptr: np.ndarray = np.asarray(rowptr, dtype=np.int64)
    counts = ptr[1:] - ptr[:-1]
    rows = np.repeat(np.arange(height, dtype=np.int32), counts)
    new = np.full(n, -1, dtype=np.int32)
    new[idx] = np.arange(len(idx), dtype=np.int32)
    rows, cols = new[rows], new[cols]
    keep = (rows >= 0) & (cols >= 0)
    rows, cols, vals = rows[keep], cols[keep], vals[keep]
    del keep
    m = sp.csr_matrix((vals, (rows, cols)), shape=(len(idx), len(idx)))
    if mat.__class__.__name__.startswith("SparseMatrixSymmetric") and not np.any(rows < cols):
        m = (m + sp.tril(m, -1).T).tocsr()  # one triangle stored
    return m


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


class ShiftTooHigh(StageError):
    """Every trial shift of the first window lies above a buckling pressure."""


class Cholesky:
    """A symmetric positive definite sparse matrix factorised by CHOLMOD's supernodal Cholesky
    (through cvxopt's ``cholmod`` module: 3-4x faster to factorise than NGSolve's sparsecholesky
    here, and 2-3x faster to solve with). Raises :class:`NotDefinite` if the matrix is not
    positive definite (CHOLMOD stops at the first non-positive pivot)."""

    def __init__(self, m: sp.spmatrix, shift_mpa: float = 0.0) -> None:
        from cvxopt import cholmod, spmatrix

        low = sp.tril(m, format="coo")
        n = m.shape[0]
        mat = spmatrix(low.data, low.row.astype(int), low.col.astype(int), (n, n))
        del low
        cholmod.options["supernodal"] = 2  # always supernodal
        self.shift_mpa = shift_mpa
        self._n = n
        self._factor = cholmod.symbolic(mat)
        try:
            cholmod.numeric(mat, self._factor)
        except ArithmeticError:  # the pivot at which the matrix stopped being positive definite
            raise NotDefinite(shift_mpa) from None

    @classmethod
    def shifted(cls, forms: Forms, shift_mpa: float) -> Cholesky:
        """``K0 + s A``: with K0 positive definite (supported), positive definite exactly when no
        buckling pressure lies in (0, s] (Sylvester's law of inertia)."""
        return cls(forms.K + shift_mpa * forms.A, shift_mpa)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        from cvxopt import cholmod, matrix

        x = matrix(np.ascontiguousarray(rhs, dtype=float).reshape(self._n))
        cholmod.solve(self._factor, x)
        return np.asarray(x).reshape(self._n)

    def operator(self) -> sla.LinearOperator:
        return sla.LinearOperator((self._n, self._n), matvec=self.solve, dtype=float)


class NotDefinite(StageError):
    """``K0 + s A`` is not positive definite: a buckling pressure lies at or below ``s``."""

    def __init__(self, shift_mpa: float) -> None:
        super().__init__(f"a buckling pressure lies below {1000 * shift_mpa:.4g} kPa")
        self.shift_mpa = shift_mpa


def definite_shift(forms: Forms, shifts: Sequence[float]) -> float:
    """The first of ``shifts`` (MPa, descending) with no buckling pressure at or below it, proved
    by a successful Cholesky factorisation of ``K0 + s A`` (kept for the window there)."""
    from sponge_fab import progress

    for shift_mpa in shifts:
        with progress.step(f"factorise K0 + sA at {1000 * shift_mpa:.3f} kPa (Cholesky: none below?)"):
            try:
                forms.cholesky(shift_mpa)
            except NotDefinite:
                continue
        return shift_mpa
    raise ShiftTooHigh(
        f"FE: buckling pressures lie below every trial shift of the first window "
        f"(lowest {1000 * shifts[-1]:.4g} kPa)"
    )
