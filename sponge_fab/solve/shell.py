"""Linear Koiter shell in NGSolve: the Hellan-Herrmann-Johnson (HHJ) bending formulation with
Regge-interpolated membrane strains, and the two load-dependent forms of linear buckling.

Formulation (Neunteufel & Schoeberl, "The Hellan-Herrmann-Johnson and TDNNS methods for linear
and nonlinear shells", Comput. Struct. 2024; NGSolve's linear hyperboloid shell example):

* unknowns: displacement ``u`` (VectorH1, order k), bending moments ``m`` (HDivDivSurface,
  order k-1, element-wise, eliminated by static condensation) and a hybrid rotation ``alpha``
  on the edges (NormalFacetSurface, order k-1);
* membrane: ``h C(I_Regge sym(P grad_S u)) : ...`` (the Regge interpolation avoids membrane
  locking), plane-stress ``C`` of the design's E and nu (no volumetric locking: the thickness
  strain is condensed out analytically, so nu -> 0.5 is harmless);
* bending: ``-12/h^3 C^-1 m : dm + <m, H_nu(u)> - sum_T int_dT m_mumu (grad u_nu_mu - alpha_mu)``.
  The normal-normal moment ``m_mumu`` and the edge rotation are shared across every edge, also
  across the 90-degree kinks where cylinders meet plates and plates meet walls: the linearised
  rotation about a kink edge is the same on both faces, so the kink angle is preserved and the
  moment passes through it. No special treatment is needed for kinks in the linear theory, but
  face normals must be oriented consistently (they are: all point out of the cavity).

Buckling forms, per unit cavity pressure (MPa), built explicitly (no automatic Hessians: the probe
found that linearising an energy with interpolated strains ignores the linearisation point):

* geometric stiffness ``KG(u, v) = int N0 : (grad_S u)^T grad_S v`` with ``N0 = h C(eps(u0))``
  the membrane force of the pre-buckling state ``u0``;
* follower-pressure load stiffness ``-d2V(u, v)``, the second variation of the cavity volume
  ``V``: ``d2V(u, v) = int v . [(div_S u) n - (grad_S u)^T n]`` (symmetrised), with ``n`` the
  outward normal of the cavity. On a closed surface this is exactly the Hessian of ``p V``.

The buckling pressure solves ``(K0 + p (KG - d2V)) phi = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import ngsolve as ngs
import numpy as np
import scipy.sparse as sp
from ngsolve import BND, CacheCF, Cross, Grad, Id, InnerProduct, OuterProduct, Sym, Trace, specialcf

from sponge_fab.mesh import ShellMesh


@dataclass
class ShellSpace:
    """The compound space (u, m, alpha), its free coupling dofs and the material constants."""

    shell: ShellMesh
    fes: ngs.FESpace
    free: ngs.BitArray
    E: float
    nu: float
    h: ngs.CoefficientFunction


def shell_space(
    shell: ShellMesh,
    E: float,
    nu: float,
    clamped: str | None = None,
    fix_xy_bbnd: str | None = None,
    periodic: bool = False,
) -> ShellSpace:
    """Build the HHJ space on ``shell``.

    ``clamped``: regex of regions whose displacement and rotation are fixed (the side walls);
    ``fix_xy_bbnd``: regex of edges with u_x = u_y = 0 (simply supported tube ends);
    ``periodic``: identify the periodic edges of a supercell mesh.
    """
    mesh, k = shell.mesh, shell.order
    opts_u: dict = {}
    opts_h: dict = {}
    if clamped:
        opts_u["dirichlet"] = clamped
        opts_h["dirichlet"] = clamped
    if fix_xy_bbnd:
        opts_u["dirichletx_bbnd"] = fix_xy_bbnd
        opts_u["dirichlety_bbnd"] = fix_xy_bbnd
    fes_u = ngs.VectorH1(mesh, order=k, **opts_u)
    fes_h = ngs.NormalFacetSurface(mesh, order=k - 1, **opts_h)
    if periodic:
        fes_u, fes_h = ngs.Periodic(fes_u), ngs.Periodic(fes_h)
    fes_m = ngs.HDivDivSurface(mesh, order=k - 1, discontinuous=True)
    fes = fes_u * fes_m * fes_h
    # keep every displacement dof in the condensed system: KG acts on them and must not be condensed
    u_dofs = fes.Range(0) if k >= 3 else range(0)  # order 2 has no element-interior u dofs
    for dof in range(u_dofs.start, u_dofs.stop):
        if fes.CouplingType(dof) == ngs.COUPLING_TYPE.LOCAL_DOF:
            fes.SetCouplingType(dof, ngs.COUPLING_TYPE.INTERFACE_DOF)
    free = ngs.BitArray(fes.FreeDofs(True))
    h = mesh.BoundaryCF(dict(shell.thickness_mm), default=0.0)
    return ShellSpace(shell, fes, free, E, nu, h)


def _frame(mesh):
    nv = specialcf.normal(3)
    tv = specialcf.tangential(3)
    return nv, Cross(nv, tv), Id(3) - OuterProduct(nv, nv)


def _stress(e, P, E: float, nu: float):
    return E / (1 - nu**2) * ((1 - nu) * e + nu * Trace(e) * P)


def stiffness(
    space: ShellSpace, spring: tuple[str, float] | None = None
) -> tuple[ngs.BilinearForm, sp.csr_matrix]:
    """The linear shell stiffness K0 (N/mm) in two parts, ``(bending, membrane)``: K0 is their sum.

    ``bending`` is the assembled form of the bending and coupling terms, statically condensed
    (the moments eliminated); ``membrane`` is the membrane stiffness (:func:`membrane_stiffness`)
    on the displacement dofs, the compound space's first block. The membrane term couples
    displacements only, and every displacement dof stays in the condensed system, so adding it
    after the condensation gives exactly the condensed form of the whole K0.

    ``spring`` = (edge regex, stiffness per length in N/mm^2) adds a weak axial spring
    ``k u_z v_z`` on those edges (removes the axial rigid motion of a free tube).
    """
    mesh, E, nu, h = space.shell.mesh, space.E, space.nu, space.h
    nv, cnv, _ = _frame(mesh)
    (u, m, al), (v, dm, dal) = space.fes.TnT()
    m, al, dm, dal = m.Trace(), al.Trace(), dm.Trace(), dal.Trace()
    gu, gv = Grad(u).Trace(), Grad(v).Trace()
    hu = (u.Operator("hesseboundary").trans * nv).Reshape((3, 3))
    hv = (v.Operator("hesseboundary").trans * nv).Reshape((3, 3))
    a = ngs.BilinearForm(space.fes, symmetric=True, condense=True)
    # -12/h^3 C^-1 m : dm with C^-1 m = (1+nu)/E (m - nu/(1+nu) tr(m) P), written as two terms
    # (m and dm are tangential, so P : dm = tr dm): NGSolve evaluates a term once per pair of
    # proxy components it couples, 9 + 9 pairs here instead of 81
    c = -12 / h**3 * (1 + nu) / E
    a += (c * InnerProduct(m, dm)) * ngs.ds
    a += (-nu / (1 + nu) * c * Trace(m) * Trace(dm)) * ngs.ds
    a += (InnerProduct(dm, hu) + InnerProduct(m, hv)).Compile() * ngs.ds
    # -m_nn (d_mu v_nu - dalpha_mu) - dm_nn (d_mu u_nu - alpha_mu) on the element edges, one term
    # per proxy pair: a single term is evaluated whole for each of its 216 component pairs (2x
    # slower); the geometry factors are cached (CacheCF: computed once per integration point, not
    # once per component pair)
    edge = ngs.ds(element_boundary=True)
    cnn, ncn, cn = CacheCF(OuterProduct(cnv, cnv)), CacheCF(OuterProduct(nv, cnv)), CacheCF(cnv)
    mnn, dmnn = InnerProduct(m, cnn), InnerProduct(dm, cnn)
    for term in (
        -mnn * InnerProduct(gv, ncn),
        -dmnn * InnerProduct(gu, ncn),
        mnn * (dal * cn),
        dmnn * (al * cn),
    ):
        a += term * edge
    if spring is not None:
        a += spring[1] * u[2] * v[2] * ngs.ds(definedon=mesh.BBoundaries(spring[0]))
    a.Assemble()
    return a, membrane_stiffness(space)


def membrane_stiffness(space: ShellSpace) -> sp.csr_matrix:
    """The membrane stiffness ``int h C(I_R eps(u)) : I_R eps(v)`` (N/mm) on the displacement
    dofs, as ``B^T D B``: ``B`` the canonical Regge interpolation of the surface strain (a sparse
    operator from the displacements to the discontinuous Regge space), ``D`` the C-weighted Regge
    mass matrix (block diagonal). The same matrix as the form with ``Interpolate()`` inside (to
    rounding), which redid the interpolation at every element for the trial and the test side.
    """
    mesh, E, nu, h = space.shell.mesh, space.E, space.nu, space.h
    k = space.shell.order
    fes_u = space.fes.components[0]
    regge = ngs.HCurlCurl(mesh, order=k - 1, discontinuous=True)
    # the Regge dofs are tangential-tangential moments, which see grad_S u only through
    # sym(P grad_S u): interpolating grad_S u itself gives the same B, 3x faster
    interp = ngs.comp.ConvertOperator(fes_u, regge, trial_cf=Grad(fes_u.TrialFunction()).Trace(), vb=BND)
    e, f = regge.TnT()
    e, f = e.Trace(), f.Trace()
    # h C(e) : f with C(e) = E/(1-nu^2) ((1-nu) e + nu tr(e) P), as two terms (f is tangential, so
    # P : f = tr f; 9 + 9 component pairs instead of 81), at the integration order of the form with
    # Interpolate(): NGSolve takes trial + test order, 2k for the displacements, 2(k - 1) here
    c = E / (1 - nu**2) * h
    d = ngs.BilinearForm(regge)
    d += ((1 - nu) * c * InnerProduct(e, f)) * ngs.ds(bonus_intorder=2)
    d += (nu * c * Trace(e) * Trace(f)) * ngs.ds(bonus_intorder=2)
    d.Assemble()
    b, dm = _csr(interp), _csr(d.mat)
    return (b.T @ (dm @ b)).tocsr()


def _csr(mat) -> sp.csr_matrix:
    """An NGSolve sparse matrix (all entries stored) as a scipy CSR copy."""
    vals, cols, rowptr = mat.CSR()
    return sp.csr_matrix((np.array(vals), np.array(cols), np.array(rowptr)), shape=(mat.height, mat.width))


def pressure_load(space: ShellSpace, sign: float = 1.0) -> ngs.LinearForm:
    """Unit cavity pressure (1 MPa) on every face, along ``sign`` times the face normal."""
    nv = specialcf.normal(3)
    v = space.fes.TestFunction()[0]
    f = ngs.LinearForm(space.fes)
    f += sign * InnerProduct(nv, v) * ngs.ds
    f.Assemble()
    return f


def membrane_force(space: ShellSpace, u0) -> ngs.CoefficientFunction:
    """Membrane force tensor N0 = h C(eps(u0)) (N/mm per MPa of pressure) of the state ``u0``."""
    k = space.shell.order
    _, _, P = _frame(space.shell.mesh)
    mesh = space.shell.mesh
    # the Regge interpolant of the strain, computed once (dual Set = canonical interpolation);
    # an Interpolate() node inside the KG integrand would redo it at every integration point
    e0 = ngs.GridFunction(ngs.HCurlCurl(mesh, order=k - 1, discontinuous=True))
    e0.Set(Sym(P * Grad(u0).Trace()), dual=True, definedon=mesh.Boundaries(".*"))
    return space.h * _stress(e0, P, space.E, space.nu)


def load_stiffness(space: ShellSpace, u0, sign: float = 1.0, follower: bool = True) -> ngs.BilinearForm:
    """Assembled ``A = KG - d2V`` per unit pressure (not condensed), on the displacement space alone
    (the compound space's first block: the same dof numbers). The form is symmetric by
    construction (N0 is symmetric, the follower term is written symmetrised), so it is assembled as
    symmetric: each element matrix once, and the global matrix exactly symmetric.

    ``sign`` orients the face normal as the cavity's outward normal; ``follower=False`` drops the
    load-stiffness term (pressure that keeps its direction) for comparison.
    """
    u, v = space.fes.components[0].TnT()
    b = ngs.BilinearForm(space.fes.components[0], symmetric=True)
    b += _load_integrand(space, u0, sign, follower, u, v) * ngs.ds
    b.Assemble()
    return b


def _load_integrand(space: ShellSpace, u0, sign: float, follower: bool, u, v):
    """Integrand of KG - d2V per unit pressure (see the module docstring)."""
    n = sign * specialcf.normal(3)
    N0 = membrane_force(space, u0)
    gu, gv = Grad(u).Trace(), Grad(v).Trace()
    form = InnerProduct(N0, gu.trans * gv)
    if follower:
        bu = Trace(gu) * n - gu.trans * n
        bv = Trace(gv) * n - gv.trans * n
        form = form - 0.5 * (InnerProduct(v, bu) + InnerProduct(u, bv))
    return form


__all__ = [
    "BND",
    "ShellSpace",
    "load_stiffness",
    "membrane_force",
    "membrane_stiffness",
    "pressure_load",
    "shell_space",
    "stiffness",
]
