"""A 3-D solid model of the body: linear buckling under cavity pressure, without volumetric locking.

Formulation (all forms built explicitly, no automatic Hessians; see docs/fe.md, "solid model"):

* unknowns: displacement ``u`` (VectorH1, order k on a mesh curved to order k) and a pressure
  ``p`` discontinuous per element (L2, order k - 2), the mixed u-p form of the small-strain
  tangent of the card: ``a((u,p),(v,q)) = 2 mu eps(u):eps(v) + p div v + q div u - p q / lambda``.
  ``P_k / P_{k-2}^disc`` is inf-sup stable on tetrahedra for k >= 2, so nu -> 1/2 does not lock;
  the pressure is eliminated element by element (static condensation), which leaves a positive
  definite matrix on ``u`` for a sparse Cholesky factorisation;
* geometric stiffness ``KG(u, v) = int sigma0 : (grad u)^T grad v dV`` with
  ``sigma0 = 2 mu eps(u0) + p0 I`` the pre-buckling stress under unit cavity pressure;
* follower-pressure load stiffness ``-d2V(u, v)`` on the cavity faces (the same surface form as the
  shell, :mod:`sponge_fab.solve.shell`), with ``n`` the cavity's outward normal (into the body);
  ``follower=False`` drops it (a pressure that keeps its direction);
* buckling: ``(K0 + p (KG - d2V)) phi = 0``. ``validate --model solid`` assembles the forms once
  (:func:`assemble_solid_forms`) and solves them with the shell's engine
  (:mod:`sponge_fab.solve.buckling`: CHOLMOD, Cholesky-proved shifts, windows per group).
  :func:`solve_solid_buckling` is the small direct path kept for the inflation's imperfection mode
  and the tests: Lanczos in K_s's inner product, ``K_s = K0 + s (KG - d2V)`` with a shift ``s``
  below the first pressure (NGSolve's sparse Cholesky, wrapped as a scipy LinearOperator).

Supports: the outer faces of the side walls fixed, or the 2 x 2 periodic supercell with one
vertex pinned (the load is self-equilibrated, so the pin carries no force).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from ngsolve import Grad, Id, InnerProduct, Sym, Trace, div, specialcf
from threadpoolctl import threadpool_limits

from sponge_fab.errors import StageError
from sponge_fab.mesh.solid import CAVITY, SUPPORTS, SolidMesh
from sponge_fab.solve.buckling import (
    BLAS_THREADS,
    Forms,
    LowerPencil,
    free_block,
    stiffness_cholesky,
)

EIG_TOL = 1e-6
# The shifted solve is trusted only if the unshifted check finds nothing below this fraction of it.
SHIFT_CHECK_TOL = 0.98


@dataclass
class SolidSpace:
    """The mixed space (u, p), its free non-condensed dofs and the Lame constants (MPa)."""

    body: SolidMesh
    fes: ngs.FESpace
    free: ngs.BitArray
    mu: float
    lam: float
    vertex_dofs: np.ndarray  # (nv, 3) dof numbers of u at each mesh vertex
    spring: tuple[str, float] | None = None  # (faces, N/mm^3): weak spring k u.v (test objects)


def solid_space(
    body: SolidMesh,
    E: float,
    nu: float,
    periodic: bool = False,
    fixed: str | None = SUPPORTS,
    fixed_z: str | None = None,
    spring: tuple[str, float] | None = None,
    p_order: int | None = None,
) -> SolidSpace:
    """Mixed space on ``body``; ``fixed`` (regex of faces with u = 0) is ignored when periodic,
    where one vertex is pinned instead; ``fixed_z``: faces with u_z = 0 only; ``p_order``: order of
    the discontinuous pressure (default k - 2; k - 1 reproduces the pure displacement element)."""
    mesh, k = body.mesh, body.order
    opts = {} if periodic or not fixed else {"dirichlet": fixed}
    if fixed_z:
        opts["dirichletz"] = fixed_z
    fes_u = ngs.VectorH1(mesh, order=k, **opts)
    if periodic:
        fes_u = ngs.Periodic(fes_u)
    fes_p = ngs.L2(mesh, order=k - 2 if p_order is None else p_order)
    fes = fes_u * fes_p
    free = ngs.BitArray(fes.FreeDofs(True))
    vdofs = np.array([fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, v))[:3] for v in range(mesh.nv)], dtype=int)
    if periodic:
        pin = _plate_vertex(mesh)
        for dof in vdofs[pin]:
            free[int(dof)] = False
    mu = E / (2 * (1 + nu))
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    return SolidSpace(body, fes, free, mu, lam, vdofs, spring)


def _plate_vertex(mesh: ngs.Mesh) -> int:
    names = mesh.GetBoundaries()
    for el in mesh.Elements(ngs.BND):
        if names[el.index] == "outer_bottom":
            return el.vertices[0].nr
    raise StageError("periodic solid cell: no bottom plate face to pin")


def _eps(u):
    return Sym(Grad(u))


def _load_form(space: SolidSpace, u0, p0, follower: bool, u, v):
    """Volume and cavity-surface integrands of A = KG - d2V per unit pressure."""
    sigma0 = 2 * space.mu * _eps(u0) + p0 * Id(3)
    vol = InnerProduct(sigma0, Grad(u).trans * Grad(v))
    if not follower:
        return vol, None
    n = -specialcf.normal(3)  # the cavity's outward normal points into the body
    gu, gv = Grad(u).Trace(), Grad(v).Trace()
    bu = Trace(gu) * n - gu.trans * n
    bv = Trace(gv) * n - gv.trans * n
    return vol, -0.5 * (InnerProduct(v.Trace(), bu) + InnerProduct(u.Trace(), bv))


def stiffness(space: SolidSpace, shifted: tuple[float, object, object, bool] | None = None):
    """Condensed K0 (or ``K0 + s A`` with ``shifted = (s, u0, p0, follower)``)."""
    (u, p), (v, q) = space.fes.TnT()
    a = ngs.BilinearForm(space.fes, symmetric=True, condense=True)
    a += (
        2 * space.mu * InnerProduct(_eps(u), _eps(v)) + p * div(v) + q * div(u) - p * q / space.lam
    ).Compile() * ngs.dx
    if space.spring is not None:
        a += (
            space.spring[1]
            * InnerProduct(u.Trace(), v.Trace())
            * ngs.ds(definedon=space.body.mesh.Boundaries(space.spring[0]))
        )
    if shifted is not None:
        s, u0, p0, follower = shifted
        vol, surf = _load_form(space, u0, p0, follower, u, v)
        a += (s * vol).Compile() * ngs.dx
        if surf is not None:
            a += (s * surf).Compile() * ngs.ds(definedon=space.body.mesh.Boundaries(CAVITY))
    a.Assemble()
    return a


def load_matrix(space: SolidSpace, u0, p0, follower: bool) -> sp.csr_matrix:
    """A = KG - d2V per unit pressure on all dofs (scipy, symmetrised)."""
    u, v = space.fes.TrialFunction()[0], space.fes.TestFunction()[0]
    b = ngs.BilinearForm(space.fes, symmetric=False)
    vol, surf = _load_form(space, u0, p0, follower, u, v)
    b += vol.Compile() * ngs.dx
    if surf is not None:
        b += surf.Compile() * ngs.ds(definedon=space.body.mesh.Boundaries(CAVITY))
    b.Assemble()
    rows, cols, vals = b.mat.COO()
    n = space.fes.ndof
    A = sp.csr_matrix((np.asarray(vals), (np.asarray(rows), np.asarray(cols))), shape=(n, n))
    return 0.5 * (A + A.T)


def unit_pressure_load(space: SolidSpace):
    """The load vector of a unit cavity pressure along the cavity's outward normal (N/MPa)."""
    v = space.fes.TestFunction()[0]
    f = ngs.LinearForm(space.fes)
    n = -specialcf.normal(3)  # the cavity's outward normal points into the body
    f += InnerProduct(n, v.Trace()) * ngs.ds(definedon=space.body.mesh.Boundaries(CAVITY))
    f.Assemble()
    return f.vec


def condensed_solve(a: ngs.BilinearForm, inv, rhs_in, out) -> None:
    """``out = A^-1 rhs_in`` for a statically condensed form ``a`` whose Schur complement is
    factorised as ``inv`` (``rhs_in`` is not changed)."""
    rhs = rhs_in.CreateVector()
    rhs.data = rhs_in
    rhs.data += a.harmonic_extension_trans * rhs
    out.data = inv * rhs
    out.data += a.harmonic_extension * out
    out.data += a.inner_solve * rhs


def assemble_solid_forms(space: SolidSpace, follower: bool = True) -> Forms:
    """The solid's forms in the shell's :class:`~sponge_fab.solve.buckling.Forms`, assembled once:
    the condensed K0 (displacements only: the element pressures are eliminated), the pre-buckling
    state under unit cavity pressure (CHOLMOD's Cholesky of K0, then the pressures recovered
    element by element) and ``A = KG - d2V`` on the same free dofs. The spectral windows, the
    Cholesky proof of the first shift and the mesh check are then the shell's
    (:mod:`sponge_fab.solve.buckling`)."""
    from sponge_fab import progress

    times: dict[str, float] = {}
    n = space.fes.ndof
    idx = np.flatnonzero(np.array([space.free[i] for i in range(n)], dtype=bool))
    with progress.step(f"assemble stiffness K0 ({len(idx)} dofs)"), ngs.TaskManager():
        t0 = time.perf_counter()
        a = stiffness(space)
        times["assemble_K0"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    K = free_block(a.mat, idx, n)
    times["to_scipy"] = time.perf_counter() - t0
    with progress.step("pre-buckling state (factorise K0, solve)"), threadpool_limits(BLAS_THREADS):
        t0 = time.perf_counter()
        k0 = stiffness_cholesky(K)
        gf0 = ngs.GridFunction(space.fes)
        rhs = unit_pressure_load(space)
        rhs.data += a.harmonic_extension_trans * rhs
        out = gf0.vec
        out[:] = 0.0
        out.FV().NumPy()[idx] = k0.solve(rhs.FV().NumPy()[idx])
        out.data += a.harmonic_extension * out
        out.data += a.inner_solve * rhs
        del k0, a
        times["prebuckling"] = time.perf_counter() - t0
    u0, p0 = gf0.components
    with progress.step("assemble load stiffness KG - d2V"), ngs.TaskManager():
        t0 = time.perf_counter()
        A_full = load_matrix(space, u0, p0, follower)
        times["assemble_KG"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    A = free_block(A_full, idx, n)
    del A_full
    pencil = LowerPencil(K, A)
    del K, A
    times["to_scipy"] += time.perf_counter() - t0
    return Forms(space, ngs.BitArray(space.free), idx, pencil, gf0, follower, times)  # type: ignore[arg-type]


@dataclass
class SolidBuckling:
    """Buckling pressures (MPa, ascending), modes (full coefficient vectors), DOFs, timings."""

    space: SolidSpace
    pcr_mpa: np.ndarray
    modes: list[np.ndarray]
    prebuckling: ngs.GridFunction
    ndof: int
    seconds: dict[str, float]


def solve_solid_buckling(
    space: SolidSpace, n_modes: int = 12, follower: bool = True, shift_mpa: float = 0.0
) -> SolidBuckling:
    """Lowest ``n_modes`` buckling pressures of the solid under unit cavity pressure."""
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    with ngs.TaskManager():
        a = stiffness(space)
        times["assemble_K0"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        inv = a.mat.Inverse(space.free, inverse="sparsecholesky")
        times["factorise"] = time.perf_counter() - t1
        gf0 = ngs.GridFunction(space.fes)
        condensed_solve(a, inv, unit_pressure_load(space), gf0.vec)
        u0, p0 = gf0.components
        t2 = time.perf_counter()
        A_full = load_matrix(space, u0, p0, follower)
        a0, inv0 = a, inv
        if shift_mpa > 0:
            a = stiffness(space, (shift_mpa, u0, p0, follower))
            inv = a.mat.Inverse(space.free, inverse="sparsecholesky")
        times["assemble_KG"] = time.perf_counter() - t2
    idx = np.flatnonzero(np.array([space.free[i] for i in range(space.fes.ndof)], dtype=bool))
    A = A_full[idx][:, idx]
    x_ng, y_ng = gf0.vec.CreateVector(), gf0.vec.CreateVector()

    def apply(op, xv: np.ndarray) -> np.ndarray:
        x_ng.FV().NumPy()[:] = 0.0
        x_ng.FV().NumPy()[idx] = xv.ravel()
        y_ng.data = op * x_ng
        return y_ng.FV().NumPy()[idx].copy()

    nf = len(idx)

    def ops(mat, matinv):
        return (
            sla.LinearOperator((nf, nf), matvec=lambda xv: apply(mat, xv), dtype=float),
            sla.LinearOperator((nf, nf), matvec=lambda xv: apply(matinv, xv), dtype=float),
        )

    t3 = time.perf_counter()
    K_op, Kinv_op = ops(a.mat, inv)
    try:
        mu, vecs = sla.eigsh(
            sla.aslinearoperator(-A),
            k=n_modes,
            M=K_op,
            Minv=Kinv_op,
            which="LA",
            tol=EIG_TOL,
            ncv=min(max(3 * n_modes, 40), nf - 1),
            v0=np.random.default_rng(0).standard_normal(nf),
        )
    except sla.ArpackNoConvergence as exc:
        raise StageError(f"solid FE eigen-solver did not converge ({exc})") from None
    times["eigen"] = time.perf_counter() - t3
    if shift_mpa > 0:
        p_low = shift_mpa + 1.0 / mu.max() if mu.max() > 0 else np.inf
        K0_op, K0inv_op = ops(a0.mat, inv0)
        mu0 = sla.eigsh(
            sla.aslinearoperator(-A),
            k=1,
            M=K0_op,
            Minv=K0inv_op,
            which="LA",
            tol=1e-2,
            ncv=min(20, nf - 1),
            v0=np.random.default_rng(1).standard_normal(nf),
        )[0][0]
        if mu0 > 0 and 1.0 / mu0 < SHIFT_CHECK_TOL * p_low:
            raise ShiftTooHigh(
                f"solid FE: a buckling pressure ({1000 / mu0:.4g} kPa) lies below "
                f"the shifted solve's lowest ({1000 * p_low:.4g} kPa)"
            )
        mu = np.where(mu > 0, 1.0 / (shift_mpa + 1.0 / np.where(mu > 0, mu, 1.0)), -1.0)
    order = np.argsort(-mu)
    mu, vecs = mu[order], vecs[:, order]
    keep = np.flatnonzero(mu > 0)
    if not len(keep):
        raise StageError("solid FE: no positive buckling pressure in the computed modes")
    modes = []
    for k in keep:
        full = np.zeros(space.fes.ndof)
        full[idx] = vecs[:, k]
        modes.append(full)
    times["total"] = time.perf_counter() - t0
    return SolidBuckling(space, 1.0 / mu[keep], modes, gf0, nf, times)


class ShiftTooHigh(StageError):
    """A buckling pressure lies below the Lanczos shift."""


__all__ = [
    "ShiftTooHigh",
    "assemble_solid_forms",
    "SolidBuckling",
    "SolidSpace",
    "condensed_solve",
    "solid_space",
    "solve_solid_buckling",
    "stiffness",
    "unit_pressure_load",
]
