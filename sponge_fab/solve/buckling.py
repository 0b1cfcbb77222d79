"""Linear buckling: pre-buckling state under unit cavity pressure, then buckling pressures of the
pencil ``(K0, A)`` with ``A = KG - d2V``: ``(K0 + p A) phi = 0``.

The forms are assembled **once per mesh** (:func:`assemble_forms`): the condensed stiffness K0,
the load stiffness A (displacement dofs only, never condensed) and the pre-buckling state. Every
spectral window is then a shift-invert Lanczos run (ARPACK ``eigsh`` in ``buckling`` mode, K0's
inner product) around its own shift ``s``: the operator ``(K0 + s A)^-1 K0`` has eigenvalues
``p / (p - s)``, largest in magnitude for the pressures nearest ``s``. ``K0 + s A`` is built by
adding the two assembled matrices (no re-assembly); factorisations are kept per shift.

A window whose shift lies below every buckling pressure (the first window, holding mode 1, and the
mesh check's) is factorised by CHOLMOD's Cholesky (through cvxopt): that factorisation exists only if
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
from typing import Any

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from sponge_fab.errors import StageError
from sponge_fab.solve.shell import ShellSpace, load_stiffness, pressure_load, stiffness

EIG_TOL = 1e-6  # ARPACK relative tolerance on p / (p - s)
# Lanczos vectors for a one-mode window (the mesh check's mode 1 from a proven shift just below
# it): on the fine periodic L36 cell 10 vectors took 11 solves, the general rule's 20 took 21.
ONE_MODE_NCV = 10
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
    pencil: LowerPencil  # K0 and A, lower triangles on one pattern (the only copy kept)
    prebuckling: ngs.GridFunction
    follower: bool
    seconds: dict[str, float] = field(default_factory=dict)
    _factors: dict[float, Factor | Cholesky] = field(default_factory=dict)

    @property
    def ndof(self) -> int:
        return len(self.idx)

    @property
    def K(self) -> sla.LinearOperator:
        """K0 as an operator (products from its lower triangle)."""
        return self.pencil.operator(1.0, 0.0)

    @property
    def A(self) -> sla.LinearOperator:
        """A as an operator (products from its lower triangle)."""
        return self.pencil.operator(0.0, 1.0)

    def matrix(self, shift_mpa: float) -> sp.csr_matrix:
        """``K0 + shift A`` as a full symmetric sparse matrix (for checks; the solver never forms it)."""
        low = self.pencil.lower(shift_mpa)
        return (low + sp.tril(low, -1).T).tocsr()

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
        # the pencil's one factor is refactorised: earlier Cholesky factors of this mesh are gone
        for s in [s for s, f in self._factors.items() if isinstance(f, Cholesky)]:
            del self._factors[s]
        try:
            with threadpool_limits(BLAS_THREADS):
                fac = self.pencil.cholesky(shift_mpa)
        finally:
            self.seconds["factorise"] = self.seconds.get("factorise", 0.0) + time.perf_counter() - t0
        self._factors[shift_mpa] = fac
        return fac

    def release(self) -> None:
        """Drop the kept factorisations and the assembled matrices (their memory) once no further
        window will be solved on this mesh; the space and the pre-buckling state stay."""
        self._factors.clear()
        empty = sp.csr_matrix((self.ndof, self.ndof))
        self.pencil = LowerPencil(empty, empty)

    def full(self, vec: np.ndarray) -> np.ndarray:
        """A free-dof vector as a full coefficient vector of the compound space."""
        out = np.zeros(self.space.fes.ndof)
        out[self.idx] = vec
        return out


class Factor:
    """``K0 + s A`` on the free dofs, factorised by NGSolve (LDL^T), applied to numpy vectors."""

    def __init__(self, forms: Forms, shift_mpa: float) -> None:
        n = forms.space.fes.ndof
        low = forms.pencil.lower(shift_mpa).tocoo()
        rows, cols = forms.idx[low.row], forms.idx[low.col]
        mat = ngs.la.SparseMatrixd.CreateFromCOO(rows, cols, low.data, n, n)
        del low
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
    K = free_block(a.mat, idx, n) + free_block(membrane, idx, n)  # see stiffness()
    del a, membrane
    times["to_scipy"] = time.perf_counter() - t0
    with progress.step("pre-buckling state (factorise K0, solve)"), threadpool_limits(BLAS_THREADS):
        t0 = time.perf_counter()
        k0 = stiffness_cholesky(K)
        f = pressure_load(space, sign)
        gf0 = ngs.GridFunction(space.fes)
        gf0.vec.FV().NumPy()[idx] = k0.solve(f.vec.FV().NumPy()[idx])  # the moments are not needed
        del k0  # (its symbolic part would serve K0 + sA too, but it holds the whole factor)
        times["prebuckling"] = time.perf_counter() - t0
    with progress.step("assemble load stiffness KG - d2V"), ngs.TaskManager():
        t0 = time.perf_counter()
        b = load_stiffness(space, gf0.components[0], sign, follower)
        times["assemble_KG"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    A = free_block(b.mat, idx, n)  # symmetric: the form is (see load_stiffness)
    del b
    times["to_scipy"] += time.perf_counter() - t0
    t0 = time.perf_counter()
    pencil = LowerPencil(K, A)
    del K, A  # the pencil's lower triangles are the only copy kept
    times["to_scipy"] += time.perf_counter() - t0
    return Forms(space, free, idx, pencil, gf0, follower, times)


def stiffness_cholesky(K: sp.spmatrix) -> Cholesky:
    """The Cholesky factor of the supported stiffness K0; a StageError if K0 is not positive
    definite (the supports leave a rigid motion free)."""
    try:
        return Cholesky(K)
    except NotDefinite:
        raise StageError(
            "FE: the stiffness K0 is not positive definite: the supports do not hold the "
            "structure (a rigid motion is free)"
        ) from None


def free_block(mat, idx: np.ndarray, n: int) -> sp.csr_matrix:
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
    # the kept rows are still in order (``new`` is increasing on idx): CSR arrays directly, no sort
    indptr = np.zeros(len(idx) + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=len(idx)), out=indptr[1:])
    m = sp.csr_matrix((vals, cols, indptr), shape=(len(idx), len(idx)))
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
    ncv = min(max(2 * k + 1, 20) if k > 1 else ONE_MODE_NCV, nf - 1)
    v0 = np.random.default_rng(0).standard_normal(nf)  # same design, same modes
    try:
        with threadpool_limits(BLAS_THREADS):
            if isinstance(fac, Cholesky):
                lam, vecs = _definite_window(forms.K, fac, k, tol, ncv, v0)
            else:
                lam, vecs = sla.eigsh(
                    forms.K,
                    k=k,
                    M=-forms.A,
                    sigma=shift_mpa,
                    mode="buckling",
                    OPinv=fac.operator(),
                    which="LM",
                    tol=tol,
                    ncv=ncv,
                    v0=v0,
                )
    except sla.ArpackNoConvergence as exc:
        raise StageError(f"FE eigen-solver did not converge ({exc})") from None
    order = np.argsort(lam)
    return lam[order], vecs[:, order]


def _definite_window(K: sp.spmatrix, fac: Cholesky, k: int, tol: float, ncv: int, v0: np.ndarray):
    """The window at a proven shift s, as a standard symmetric eigenproblem: with
    ``P (K0 + sA) P' = L L'``, ``S = L^-1 P K0 P' L^-T`` has the eigenvalues ``mu = p / (p - s)``
    (all buckling pressures lie above s, so the nearest ones have the largest mu) and the vectors
    ``y = L' P phi``. ARPACK's standard mode needs one application of S per step (two triangular
    solves, a K0 product); the buckling mode also takes K0-inner products, two more K0 products a
    step. Returns (p, phi) as the buckling mode does."""
    lam_mu, y = sla.eigsh(fac.whitened(K), k=k, which="LA", tol=tol, ncv=ncv, v0=v0)
    # mu < 1 is a negative pressure (a mode the load stiffens; the caller drops p <= 0), mu = 1 a
    # pressure at infinity (dropped here); mu <= 0 cannot occur above a proven shift
    keep = lam_mu != 1.0
    lam_mu, y = lam_mu[keep], y[:, keep]
    return fac.shift_mpa * lam_mu / (lam_mu - 1.0), fac.unwhiten(y)


class ShiftTooHigh(StageError):
    """Every trial shift of the first window lies above a buckling pressure."""


class Cholesky:
    """A symmetric positive definite sparse matrix factorised by CHOLMOD's supernodal Cholesky
    (through cvxopt's ``cholmod`` module: 3-4x faster to factorise than NGSolve's sparsecholesky
    here, and 2-3x faster to solve with). Raises :class:`NotDefinite` if the matrix is not
    positive definite (CHOLMOD stops at the first non-positive pivot).

    ``symbolic``: a CHOLMOD symbolic factor of the same pattern to refactorise in place (see
    :class:`LowerPencil`); by default the matrix gets its own."""

    def __init__(self, m: sp.spmatrix | Any, shift_mpa: float = 0.0, symbolic: Any = None) -> None:
        from cvxopt import cholmod

        mat = m if symbolic is not None else _cvxopt_lower(m)
        cholmod.options["supernodal"] = 2  # always supernodal
        self.shift_mpa = shift_mpa
        self._n = mat.size[0]
        self.factor = symbolic if symbolic is not None else cholmod.symbolic(mat)
        try:
            cholmod.numeric(mat, self.factor)
        except ArithmeticError:  # the pivot at which the matrix stopped being positive definite
            raise NotDefinite(shift_mpa) from None

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        from cvxopt import cholmod, matrix

        x = matrix(np.ascontiguousarray(rhs, dtype=float).reshape(self._n))
        cholmod.solve(self.factor, x)
        return np.asarray(x).reshape(self._n)

    def operator(self) -> sla.LinearOperator:
        return sla.LinearOperator((self._n, self._n), matvec=self.solve, dtype=float)

    def whitened(self, K: sp.spmatrix) -> sla.LinearOperator:
        """``L^-1 P K P' L^-T`` for this factor ``P M P' = L L'`` (symmetric)."""
        from cvxopt import cholmod, matrix

        n = self._n

        def apply(x: np.ndarray) -> np.ndarray:
            b = matrix(np.ascontiguousarray(x, dtype=float).reshape(n))
            cholmod.solve(self.factor, b, sys=5)  # L' t = x
            cholmod.solve(self.factor, b, sys=8)  # P' t
            b = matrix(K @ np.asarray(b).reshape(n))
            cholmod.solve(self.factor, b, sys=7)  # P t
            cholmod.solve(self.factor, b, sys=4)  # L t' = t
            return np.asarray(b).reshape(n)

        return sla.LinearOperator((n, n), matvec=apply, dtype=float)

    def unwhiten(self, y: np.ndarray) -> np.ndarray:
        """``P' L^-T y`` for the columns of ``y``: from :meth:`whitened`'s vectors to the pencil's."""
        from cvxopt import cholmod, matrix

        b = matrix(np.asfortranarray(y, dtype=float))
        cholmod.solve(self.factor, b, sys=5)
        cholmod.solve(self.factor, b, sys=8)
        return np.asarray(b)


def _cvxopt_lower(m: sp.spmatrix) -> Any:
    """The lower triangle of the symmetric ``m`` as a cvxopt sparse matrix (index arrays passed
    as cvxopt matrices: 3x faster than numpy arrays, which cvxopt reads element by element)."""
    from cvxopt import matrix, spmatrix

    low = sp.tril(m, format="coo")
    return spmatrix(matrix(low.data), matrix(low.row.astype(int)), matrix(low.col.astype(int)), m.shape)


class LowerPencil:
    """``K0`` and ``A`` of one mesh as lower triangles on ONE pattern (their union, explicit zeros
    kept), in cvxopt's index form. ``K0 + s A`` is then a data vector for any ``s``, every such
    matrix has the same pattern, and CHOLMOD's symbolic analysis (fill-reducing ordering,
    supernodes) is done once per mesh; each factorisation refactorises that one factor in place
    (after a failed one too). So at most one Cholesky factor of a mesh is alive at a time.

    It is the only copy of K0 and A that a mesh keeps: products come from the lower triangles
    (:meth:`operator`), the LDL^T windows take :meth:`lower`. On the L46 4 x 4 the full CSR
    matrices and a separate pencil had raised the peak from 1671 to 1789 MiB; alone it is 1527 MiB."""

    def __init__(self, K: sp.spmatrix, A: sp.spmatrix) -> None:
        from cvxopt import matrix

        lk, la = sp.tril(K, format="coo"), sp.tril(A, format="coo")
        n = K.shape[0]
        rows = np.concatenate([lk.row, la.row])
        cols = np.concatenate([lk.col, la.col])
        zk, za = np.zeros(lk.nnz), np.zeros(la.nnz)
        # the same index arrays for both: the same summed pattern, zeros kept (scipy prunes none)
        k = sp.csc_matrix((np.concatenate([lk.data, za]), (rows, cols)), shape=(n, n))
        a = sp.csc_matrix((np.concatenate([zk, la.data]), (rows, cols)), shape=(n, n))
        del lk, la, rows, cols, zk, za
        k.has_sorted_indices = a.has_sorted_indices = False
        k.sort_indices()
        a.sort_indices()
        if not (np.array_equal(k.indptr, a.indptr) and np.array_equal(k.indices, a.indices)):
            raise StageError("FE: K0 and A could not be put on one sparsity pattern")  # never seen
        self.n = n
        self._low = k  # K0's lower triangle (CSC); A's values on the same pattern:
        self._a = a.data
        del a
        self._diag_k = k.diagonal()
        self._diag_a = sp.csc_matrix((self._a, k.indices, k.indptr), shape=(n, n)).diagonal()
        self._rows = matrix(k.indices.astype(int))
        self._cols = matrix(np.repeat(np.arange(n), np.diff(k.indptr)).astype(int))
        self._symbolic: Any = None

    def lower(self, shift_mpa: float) -> sp.csc_matrix:
        """The lower triangle of ``K0 + shift A`` (CSC, the pencil's pattern)."""
        low = self._low
        return sp.csc_matrix((low.data + shift_mpa * self._a, low.indices, low.indptr), shape=low.shape)

    def operator(self, k: float, a: float) -> sla.LinearOperator:
        """``k K0 + a A`` as a symmetric operator: ``L x + L' x - diag(L) x`` of its lower triangle."""
        base = self._low
        data = base.data if (k, a) == (1.0, 0.0) else k * base.data + a * self._a
        low = sp.csc_matrix((data, base.indices, base.indptr), shape=base.shape)
        diag = k * self._diag_k + a * self._diag_a
        lt = low.T  # CSR view, no copy

        def apply(x: np.ndarray) -> np.ndarray:
            x = np.asarray(x).reshape(-1)
            return low @ x + lt @ x - diag * x

        return sla.LinearOperator(low.shape, matvec=apply, dtype=float)

    def matrix(self, shift_mpa: float) -> Any:
        """``K0 + shift A`` (lower triangle) as a cvxopt sparse matrix on the pencil's pattern."""
        from cvxopt import matrix, spmatrix

        return spmatrix(
            matrix(self._low.data + shift_mpa * self._a), self._rows, self._cols, (self.n, self.n)
        )

    def cholesky(self, shift_mpa: float) -> Cholesky:
        """The Cholesky factor of ``K0 + shift A``: with K0 positive definite (supported), it
        exists exactly when no buckling pressure lies in (0, s] (Sylvester's law of inertia);
        raises :class:`NotDefinite` otherwise."""
        from cvxopt import cholmod

        mat = self.matrix(shift_mpa)
        if self._symbolic is None:
            cholmod.options["supernodal"] = 2
            self._symbolic = cholmod.symbolic(mat)
        return Cholesky(mat, shift_mpa, symbolic=self._symbolic)


class NotDefinite(StageError):
    """``K0 + s A`` is not positive definite: a buckling pressure lies at or below ``s``."""

    def __init__(self, shift_mpa: float) -> None:
        super().__init__(f"a buckling pressure lies below {1000 * shift_mpa:.4g} kPa")
        self.shift_mpa = shift_mpa


# Trial shifts of a window that must hold mode 1, as fractions of an estimate of mode 1 (the
# analytical pcr, which has stayed within 25 % of FE and the measurements on every published
# sample), tried downwards until K0 + sA factorises by Cholesky (the proof, definite_shift); the
# nearer the shift to mode 1, the fewer Lanczos steps.
FIRST_SHIFTS = (0.9, 0.75, 0.6, 0.45, 0.3, 0.15)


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
