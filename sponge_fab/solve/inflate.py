"""Geometrically nonlinear, volume-controlled inflation of the solid body (issue 11).

Formulation (docs/inflate.md):

* the body is the linear solid model's mesh and mixed space (:mod:`sponge_fab.mesh.solid`,
  :func:`sponge_fab.solve.solid.solid_space`): displacement ``u`` P3 on a mesh curved to order 3,
  a pressure ``q`` discontinuous P1 per element, condensed element by element; side walls fixed, or
  the 2 x 2 periodic cell with one vertex pinned;
* material: compressible neo-Hookean in mixed form,
  ``W = mu/2 (tr C - 3) - mu ln J + q (J - 1) - q^2 / (2 lambda)``; eliminating ``q`` gives
  ``lambda/2 (J - 1)^2``, and the linearisation is the linear solid's ``2 mu eps:eps + q div v +
  q' div u - q q'/lambda``, so small inflations reproduce the linear model exactly;
* cavity volume on the deformed cavity faces, ``V(u) = int (Z + u_z) (Cof(F) N)_z dA``, with N
  the cavity's outward normal. Only the z component is used: on the periodic cell the cavity is
  open at the cell's side planes, whose deformed images are translates of each other (periodic
  u), so their contributions cancel; on a closed cavity it equals ``(1/3) int x . Cof(F) N dA``;
* control: the volume change ``dV`` is prescribed, the cavity pressure ``p`` is the Lagrange
  multiplier: stationary points of ``int W dX - p (V(u) - V0 - dV)``. The Hessian of ``- p V`` is
  the follower-load stiffness, so the pressure follows the wall automatically. Both energies are
  NGSolve ``Variation`` forms (no interpolated strains: the automatic Hessian is exact);
* Newton on the bordered system ``[K, -b; dc/du, dc/dp]`` (``K`` the condensed tangent at fixed
  p, ``b = dV/du``, ``c`` the path equation, :class:`Constraint`), solved with one factorisation
  of ``K`` and two solves; the factorisation is kept while the residual falls fast enough (a
  chord step), else refreshed; each update is damped until a merit falls. ``K`` is indefinite
  after buckling (unstable under pressure control); the bordered system stays regular, which is
  why the path passes the pressure maximum;
* imperfection: the reference geometry is displaced by ``a h`` times the seed, stress free: the
  linear solid model's buckling mode 1 on the same mesh plus the lowest mode of each other lobe
  count within ``choices.SEED_WINDOW`` of it, summed (max |u| = 1 at the vertices);
* path: the first step volume controlled, then pseudo arc length in displacement, volume and
  pressure (so the path is followed where the volume turns back after the pressure maximum),
  steps halved when Newton fails or the path turns sharply, grown after easy steps; the
  predictor is the quadratic through the last three states (the secant of the last two at the
  second step).

Units: mm, N, MPa inside; the result reports kPa and mm^3.
"""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import ngsolve as ngs
import numpy as np
from ngsolve import Cof, Det, Grad, Id, Trace, log, specialcf
from scipy.sparse.linalg import LinearOperator, eigsh

from sponge_fab import interrupts, progress
from sponge_fab.analytical import predict
from sponge_fab.choices import IMPERFECTION_H, SEED_WINDOW
from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh.budget import check_size
from sponge_fab.mesh.solid import CAVITY, SolidMesh, mesh_body
from sponge_fab.solve.buckling import FIRST_SHIFTS, definite_shift, window
from sponge_fab.solve.modes import CellMode, cell_modes, classify, lobes_of
from sponge_fab.solve.pcr_rule import PcrReading, on_volume_path, read_pcr
from sponge_fab.solve.pores import PoreSection, contact_onset, plane_cut, pore_section
from sponge_fab.solve.solid import SolidSpace, assemble_solid_forms, condensed_solve, solid_space
from sponge_fab.solve.solid_model import cylinder_vertices

# Newton: converged when the free residual is below RES_TOL x (analytical pcr) x |dV/du| and the
# volume is met to VOL_TOL x V0; a chord step (old factorisation, also the last step's) is kept
# while the residual falls by at least CHORD_RATE per iteration. An attempt is given up after
# MAX_ITER iterations, when it would need more than MAX_FACT factorisations, or when its merit has
# not halved over the last STALL_ITER iterations (chord iterations are cheap: two solves and a
# residual, against a factorisation's 10-100 of them).
RES_TOL = 1e-7
VOL_TOL = 1e-9
MAX_ITER = 20
MAX_FACT = 8
STALL_ITER = 5
CHORD_RATE = 0.25
LINE_SEARCH = 5  # halvings of a Newton update before the step is given up
# Step control in dV, as fractions of the linear volume change at the analytical pcr.
FIRST_STEP = 1 / 8
MIN_STEP = 1 / 512
MAX_STEP = 1 / 4
GROW = 1.5
# a step may grow after one that converged in at most EASY_ITER iterations or with at most
# EASY_FACT factorisations (chord iterations from the last state's factorisation are cheap)
EASY_ITER = 4
EASY_FACT = 1
COS_TURN = math.cos(math.radians(15))  # the path turned by more than this: halve the next step
MAX_STEPS = 400
# after a snap-back (the volume turns back), the path may run this many states on branches that
# are unstable under volume control before it must be past its largest volume again
SNAP_STEPS = 30
PATTERN_VOLUME = 1.2  # the pattern is read at this multiple of the volume change at pcr
# a cell is well past its buckling once the pressure exceeds its analytical pcr by this factor
# (the analytical pcr has stayed within 25 % of FE and the measurements on every published sample)
LATER_BUCKLE = 1.25
# the imperfection's modes are picked among the 2 x cells + SEED_EXTRA lowest (choices.SEED_WINDOW):
# a lobe count's lowest modes come in a group of two per cell (the cos and sin orientations), so
# this reaches past one whole group into the next (the periodic L36 cell: eight three-lobe modes
# within 0.8 %, then the two-lobe ones)
SEED_EXTRA = 4
# A snap-back is jumped at fixed volume (:func:`jump_at_fixed_volume`), in at most JUMP_STAGES
# descents (a descent that ends on a saddle goes on along its unstable mode); each descent takes
# steps of the amplitude as multiples of the path's last step past the turn (first JUMP_FIRST,
# grown by GROW after each converged one up to JUMP_MAX, halved on failure down to JUMP_MIN), at
# most JUMP_STEPS of them, given up if the energy has only risen after JUMP_UPHILL; the state it
# rests in must be stable at fixed volume and differ from the turning state by JUMP_DISTINCT
# (relative |u|).
JUMP_STAGES = 3
JUMP_FIRST = 0.5
JUMP_MAX = 8.0
JUMP_MIN = 1 / 64
JUMP_STEPS = 40
JUMP_UPHILL = 4
JUMP_DISTINCT = 0.05
# the valley's bottom on the jump's last step: regula falsi (Illinois) until the energy's slope is
# JUMP_FLAT of that at the step's ends (then the state meets Newton's tolerance nearly as it is),
# at most JUMP_BRACKET guesses
JUMP_FLAT = 1e-4
JUMP_BRACKET = 12


@dataclass(frozen=True)
class PathPoint:
    """One converged state: volume change (mm^3), cavity pressure (MPa), Newton iterations,
    factorisations and the dV step that led to it (mm^3); ``jumped``: the state a jump at fixed
    volume landed on (:func:`jump_at_fixed_volume`), at the volume of the state before the turn."""

    dv_mm3: float
    p_mpa: float
    iterations: int
    factorisations: int
    step_mm3: float
    jumped: bool = False

    @property
    def p_kpa(self) -> float:
        return 1000.0 * self.p_mpa


@dataclass(frozen=True)
class Snap:
    """Where the equilibrium path turns back in volume (a snap-back) and comes back: the state
    ``start`` is the largest volume so far, the path then runs on branches that are unstable under
    volume control until the state ``end``, the first whose volume exceeds it again. The
    experiment, which prescribes the volume, jumps at ``dv_mm3`` from ``p_from_mpa`` to
    ``p_to_mpa``, the pressure of the path where it returns to that volume (linear between the
    states ``end - 1`` and ``end``), or, where the path did not come back but a jump was computed
    (``computed``, :func:`jump_at_fixed_volume`), the pressure of the state it landed on, ``end``."""

    start: int
    end: int
    dv_mm3: float
    p_from_mpa: float
    p_to_mpa: float
    computed: bool = False

    @property
    def skipped(self) -> int:
        """The states between the two ends, on branches unstable under volume control."""
        return self.end - self.start - 1


def volume_controlled(points: list[PathPoint]) -> np.ndarray:
    """Which states lie on the path the experiment follows when it prescribes the volume
    (:func:`~sponge_fab.solve.pcr_rule.on_volume_path`, the rule the pcr reading uses): the
    reference, and every state whose volume exceeds every earlier state's. Where the equilibrium
    path turns back in volume, the states until it passes its largest volume again lie on branches
    that are unstable under volume control: the body jumps over them (:func:`snaps`). A state a
    computed jump landed on (``PathPoint.jumped``) is on it, at the turn's volume."""
    keep = on_volume_path(np.array([pt.dv_mm3 for pt in points]))
    keep[[k for k, pt in enumerate(points) if pt.jumped]] = True
    return keep


def snaps(points: list[PathPoint]) -> list[Snap]:
    """The jumps of the volume-controlled path (:class:`Snap`), in order; a path that ends before
    it returns to its largest volume ends in an open snap, which is not listed."""
    keep = volume_controlled(points)
    out = []
    k = 1
    while k < len(points):
        if keep[k]:
            k += 1
            continue
        start = k - 1
        end = next((j for j in range(k, len(points)) if keep[j]), None)
        if end is None:
            break
        top, a, b = points[start], points[end - 1], points[end]
        if b.jumped:
            out.append(Snap(start, end, top.dv_mm3, top.p_mpa, b.p_mpa, computed=True))
        else:
            f = (top.dv_mm3 - a.dv_mm3) / (b.dv_mm3 - a.dv_mm3)
            out.append(Snap(start, end, top.dv_mm3, top.p_mpa, a.p_mpa + f * (b.p_mpa - a.p_mpa)))
        k = end + 1
    return out


@dataclass
class InflationResult:
    """A computed pressure-volume path (see module doc)."""

    design: str
    supports: str
    fidelity: str
    dofs: int
    v0_mm3: float
    compliance_mm3_per_mpa: float
    imperfection: dict
    points: list[PathPoint] = field(default_factory=list)
    pcr: PcrReading | None = None
    stopped: str = ""  # why the path ended early ("" if it reached its target)
    notes: list[str] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)
    design_key: str = ""  # Design.inflation_key() of the inflated design
    pattern: str | None = None  # the post-buckling pattern, read at ``pattern_at``
    pattern_at: PathPoint | None = None
    cells: list[CellMode] = field(default_factory=list)  # each cell's reading there
    states: list[np.ndarray] = field(default_factory=list, repr=False)  # vertex u per point (mm)
    # each pore's mid-height section at every state (sponge_fab.solve.pores), by (row, col)
    pores: dict[tuple[int, int], list[PoreSection]] = field(default_factory=dict)
    # the object diameter (mm) and the contact onset (kPa, None: not reached) of cells with an object
    objects: dict[tuple[int, int], tuple[float, float | None]] = field(default_factory=dict)
    snaps: list[Snap] = field(default_factory=list)  # the jumps of the volume-controlled path
    # each jump computed at fixed volume (jump_at_fixed_volume): how, and what it cost
    jumps: list[dict] = field(default_factory=list)
    # the signal (SIGINT 2, SIGTERM 15) that ended the path, with inflate(interruptible=True)
    interrupted: int | None = None

    @property
    def pcr_kpa(self) -> float | None:
        return None if self.pcr is None or self.pcr.p_mpa is None else 1000.0 * self.pcr.p_mpa


@dataclass
class InflationProblem:
    """The assembled nonlinear problem on one mesh, and the state (coefficients, pressure)."""

    space: SolidSpace
    energy: ngs.BilinearForm  # int W dX - p V(u), condensed
    volume_form: ngs.BilinearForm  # V(u)
    pressure: ngs.Parameter  # the Lagrange multiplier p (MPa)
    state: ngs.GridFunction
    mask: np.ndarray  # free dofs (local ones included) as a boolean array
    v0_mm3: float
    p_scale_mpa: float
    compliance_mm3_per_mpa: float = 1.0
    u_per_volume: float = 1.0  # |du| / dV on the linear branch (coefficient norm, mm / mm^3)
    u_dofs: np.ndarray | None = None  # the displacement coefficients (a boolean mask)
    deformation: ngs.GridFunction | None = None  # the imperfection (reference displacement)
    # the tangent's factorisation, refactorised in place (numeric phase only: the pattern is fixed)
    tangent_inverse: object | None = None

    @property
    def p_mpa(self) -> float:
        return self.pressure.Get()

    def volume(self, vec=None) -> float:
        return self.volume_form.Energy(self.state.vec if vec is None else vec)

    def vertex_displacement(self) -> np.ndarray:
        """Displacement (nv, 3) at the mesh vertices (mm)."""
        return self.state.vec.FV().NumPy()[self.space.vertex_dofs].copy()


def _cavity_volume_integrand(u):
    """(Z + u_z) (Cof(F) N)_z on the cavity faces; N = the cavity's outward normal (into the body).
    Cof(F) N needs only the surface gradient: Cof(A)(t1 x t2) = (A t1) x (A t2) for tangents t."""
    n = -specialcf.normal(3)
    fs = Id(3) + Grad(u).Trace()
    return (ngs.z + u[2]) * (Cof(fs) * n)[2]


def build_problem(space: SolidSpace, deformation: ngs.GridFunction | None = None) -> InflationProblem:
    """The energy and volume forms on ``space`` (the mesh already carries ``deformation``)."""
    fes, mu, lam = space.fes, space.mu, space.lam
    mesh = space.body.mesh
    u, q = fes.TrialFunction()
    F = Id(3) + Grad(u)
    J = Det(F)
    W = mu / 2 * (Trace(F.trans * F) - 3) - mu * log(J) + q * (J - 1) - q * q / (2 * lam)
    pressure = ngs.Parameter(0.0)
    vint = _cavity_volume_integrand(u)
    cavity = mesh.Boundaries(CAVITY)
    energy = ngs.BilinearForm(fes, symmetric=True, condense=True)
    energy += ngs.Variation(W.Compile() * ngs.dx)
    energy += ngs.Variation((-pressure * vint).Compile() * ngs.ds(definedon=cavity))
    volume_form = ngs.BilinearForm(fes)
    volume_form += ngs.Variation(vint.Compile() * ngs.ds(definedon=cavity))
    state = ngs.GridFunction(fes)
    local = fes.FreeDofs(False)
    mask = np.array([bool(local[i]) for i in range(fes.ndof)], dtype=bool)
    coupling = np.array([bool(space.free[i]) for i in range(fes.ndof)], dtype=bool)
    all_coupling = np.array([bool(fes.FreeDofs(True)[i]) for i in range(fes.ndof)], dtype=bool)
    mask &= ~(all_coupling & ~coupling)  # the pinned vertex of a periodic cell
    v0 = volume_form.Energy(state.vec)
    problem = InflationProblem(
        space, energy, volume_form, pressure, state, mask, v0, 1.0, deformation=deformation
    )
    u_range = fes.Range(0)
    u_dofs = np.zeros(fes.ndof, dtype=bool)
    u_dofs[u_range.start : u_range.stop] = True
    problem.u_dofs = u_dofs & mask
    return problem


class _Factorisation:
    """The condensed tangent's factorisation. The problem keeps one NGSolve factorisation and
    refactorises it in place (its ordering and symbolic phase are the mesh's), so there is only
    one: :meth:`refresh` factorises the tangent at the current state, and until then
    :meth:`solve` uses the state last factorised (a chord)."""

    def __init__(self, problem: InflationProblem) -> None:
        self.problem = problem

    @property
    def ready(self) -> bool:
        """Whether any state has been factorised yet."""
        return self.problem.tangent_inverse is not None

    def refresh(self) -> None:
        problem = self.problem
        with ngs.TaskManager():
            problem.energy.AssembleLinearization(problem.state.vec)
            if problem.tangent_inverse is None:
                problem.tangent_inverse = problem.energy.mat.Inverse(
                    problem.space.free, inverse="sparsecholesky"
                )
            else:
                problem.tangent_inverse.Update()  # type: ignore[attr-defined]

    def solve(self, rhs_in, out) -> None:
        """``out = K^-1 rhs_in`` through the condensation (``rhs_in`` is not changed)."""
        with ngs.TaskManager():
            condensed_solve(self.problem.energy, self.problem.tangent_inverse, rhs_in, out)


@dataclass(frozen=True)
class Constraint:
    """The path equation closing the bordered system, in volume units (mm^3):
    ``c = w <tu, u - u_anchor> + tv (dV - dv_anchor) + tp (p - p_anchor) / k - ds``, with ``k``
    (MPa/mm^3) turning a pressure into a volume and ``w`` (mm^3/mm^2) a displacement (dot products of
    the displacement coefficients). Volume control: ``tv = 1`` and nothing else, ``dv_anchor`` the
    target; pseudo arc length: ``(tu, tv, tp)`` the unit secant of the path in that norm, the
    anchor the last state, ``ds`` the step."""

    tv: float
    tp: float
    dv_anchor: float
    p_anchor: float
    ds: float
    k: float
    w: float = 0.0
    tu: np.ndarray | None = None
    u_anchor: np.ndarray | None = None

    @classmethod
    def volume(cls, target_mm3: float) -> Constraint:
        return cls(1.0, 0.0, target_mm3, 0.0, 0.0, 1.0)

    def value(self, dv_mm3: float, p_mpa: float, u: np.ndarray) -> float:
        c = self.tv * (dv_mm3 - self.dv_anchor) + self.tp * (p_mpa - self.p_anchor) / self.k - self.ds
        if self.tu is not None:
            c += self.w * float(self.tu @ (u - self.u_anchor))
        return c

    def dot(self, b, y) -> float:
        """The constraint's derivative applied to an update ``y`` of the coefficients."""
        out = self.tv * ngs.InnerProduct(b, y)
        if self.tu is not None:
            out += self.w * float(self.tu @ y.FV().NumPy())
        return out


def newton(problem: InflationProblem, constraint: Constraint | float):
    """Solve the bordered system closed by ``constraint`` (a float: volume control at that
    dV, mm^3); the state and pressure are updated in place. The first iteration is a chord step
    with the factorisation of the state last factorised (the last state, or the reference), kept
    if its full update cuts the merit ``|r| + |c| |b| / C`` CHORD_RATE-fold (C = the linear
    compliance: a volume error read as a pressure error). Every other update is damped (halved up
    to LINE_SEARCH times) until the merit falls; a chord update that fails either test is redone
    with a fresh factorisation. Returns (converged, iterations, factorisations)."""
    if not isinstance(constraint, Constraint):
        constraint = Constraint.volume(float(constraint))
    vecs = _NewtonVectors(problem)
    fact = _Factorisation(problem)
    n_fact, last_norm, refresh = 0, math.inf, not fact.ready
    merit, r_norm, c, b_norm = _residual(problem, constraint, vecs.res, vecs.b)
    if not math.isfinite(merit):  # the predictor's state (an update is accepted only if it falls)
        return False, 1, 0
    merits = [merit]
    for it in range(1, MAX_ITER + 1):
        if r_norm <= RES_TOL * problem.p_scale_mpa * b_norm and abs(c) <= VOL_TOL * problem.v0_mm3:
            return True, it - 1, n_fact
        if len(merits) > STALL_ITER and merit > 0.5 * merits[-1 - STALL_ITER]:
            return False, it - 1, n_fact
        update = None
        if not (refresh or r_norm > CHORD_RATE * last_norm):  # a chord
            first = it == 1  # the last state's factorisation: one full update, cut CHORD_RATE-fold
            bar, halvings = (CHORD_RATE, 0) if first else (1.0, LINE_SEARCH)
            update = _damped_update(problem, constraint, fact, vecs, merit, c, bar, halvings)
            if update is None:
                _residual(problem, constraint, vecs.res, vecs.b)  # res and b of the iterate again
        if update is None:
            if n_fact == MAX_FACT:
                return False, it, n_fact
            fact.refresh()
            n_fact += 1
            update = _damped_update(problem, constraint, fact, vecs, merit, c, 1.0, LINE_SEARCH)
            if update is None:
                return False, it, n_fact
        trial, alpha = update
        last_norm = r_norm
        merit, r_norm, c, b_norm = trial
        merits.append(merit)
        refresh = alpha < 1  # a damped step: the tangent has changed, refresh it
    return False, MAX_ITER, n_fact


class _NewtonVectors:
    """Newton's work vectors: the residual and dV/du of the current iterate (``res``, ``b``), the
    two solutions and the iterate an update starts from."""

    def __init__(self, problem: InflationProblem) -> None:
        vec = problem.state.vec
        self.res, self.b, self.y1, self.y2, self.base = (vec.CreateVector() for _ in range(5))


def _damped_update(
    problem: InflationProblem,
    constraint: Constraint,
    fact: _Factorisation,
    v: _NewtonVectors,
    merit: float,
    c: float,
    bar: float,
    halvings: int,
):
    """One bordered Newton update with ``fact``, damped (halved up to ``halvings`` times) until
    the merit falls below ``bar`` x ``merit``: returns (the accepted state's ``_residual``, the
    damping), the new state in place; or None, the iterate restored (``v.res`` and ``v.b`` then
    hold the last trial's)."""
    st = problem.state
    fact.solve(v.res, v.y1)
    v.y1.data *= -1.0  # K^-1 (-r)
    fact.solve(v.b, v.y2)
    v.y1.FV().NumPy()[~problem.mask] = 0.0
    v.y2.FV().NumPy()[~problem.mask] = 0.0
    denom = constraint.dot(v.b, v.y2) + constraint.tp / constraint.k
    if not math.isfinite(denom) or denom == 0.0:
        return None
    dp = (-c - constraint.dot(v.b, v.y1)) / denom
    v.y1.data += dp * v.y2  # the full update of u (and the element pressures)
    v.base.data = st.vec
    p_base, alpha = problem.p_mpa, 1.0
    for _ in range(halvings + 1):
        st.vec.data = v.base + alpha * v.y1
        problem.pressure.Set(p_base + alpha * dp)
        trial = _residual(problem, constraint, v.res, v.b)
        if trial[0] < bar * merit:
            return trial, alpha
        alpha /= 2
    st.vec.data = v.base
    problem.pressure.Set(p_base)
    return None


def _residual(problem: InflationProblem, constraint: Constraint, res, b) -> tuple[float, float, float, float]:
    """Fill ``res`` (free residual) and ``b`` (dV/du); return (merit, |r|, constraint value, |b|)."""
    with ngs.TaskManager():
        problem.energy.Apply(problem.state.vec, res)
        problem.volume_form.Apply(problem.state.vec, b)
    res.FV().NumPy()[~problem.mask] = 0.0
    b.FV().NumPy()[~problem.mask] = 0.0
    c = constraint.value(problem.volume() - problem.v0_mm3, problem.p_mpa, problem.state.vec.FV().NumPy())
    r_norm = float(np.linalg.norm(res.FV().NumPy()))
    b_norm = float(np.linalg.norm(b.FV().NumPy()))
    merit = r_norm + abs(c) * b_norm / problem.compliance_mm3_per_mpa
    return (merit if math.isfinite(merit) else math.inf), r_norm, c, b_norm


def linear_compliance(problem: InflationProblem) -> float:
    """dV/dp of the linear (small-strain) problem at the reference state (mm^3/MPa); also kept
    on ``problem`` (Newton's merit weighs volume errors with it)."""
    saved, p = problem.state.vec.CreateVector(), problem.p_mpa
    saved.data = problem.state.vec
    problem.state.vec[:] = 0.0
    problem.pressure.Set(0.0)
    fact = _Factorisation(problem)
    fact.refresh()
    b, y = problem.state.vec.CreateVector(), problem.state.vec.CreateVector()
    problem.volume_form.Apply(problem.state.vec, b)
    b.FV().NumPy()[~problem.mask] = 0.0
    fact.solve(b, y)
    y.FV().NumPy()[~problem.mask] = 0.0
    problem.state.vec.data = saved
    problem.pressure.Set(p)
    problem.compliance_mm3_per_mpa = ngs.InnerProduct(b, y)
    u_dofs = problem.u_dofs
    problem.u_per_volume = float(np.linalg.norm(y.FV().NumPy()[u_dofs])) / problem.compliance_mm3_per_mpa
    return problem.compliance_mm3_per_mpa


def buckling_modes(space: SolidSpace, p_an_mpa: float, k: int) -> tuple[list[np.ndarray], list[float], float]:
    """The ``k`` lowest linear buckling modes of the solid model on ``space``'s mesh, as
    coefficient vectors of ``space`` scaled to max |u| = 1 at the vertices with the largest
    vertex component positive (so the sign does not depend on the eigen-solver). Solved by the FE
    stage's engine: the forms assembled once, a shift proved below mode 1 by Cholesky (the first
    window's trial shifts, fractions of the analytical pcr ``p_an_mpa``), one window of ``k``
    modes. Returns (vectors, their pcr in MPa ascending, the shift)."""
    try:
        forms = assemble_solid_forms(space, follower=True)
        try:
            shift_mpa = definite_shift(forms, [f * p_an_mpa for f in FIRST_SHIFTS])
            lam, vecs = window(forms, shift_mpa, k)
        finally:
            forms.release()
        keep = [m for m in range(len(lam)) if lam[m] > 0]
        if not keep or keep[0] != 0:
            raise StageError("inflate: the linear buckling solve for the imperfection found no mode")
        full = [forms.full(vecs[:, m]) for m in keep]
    except StageError:
        raise
    except Exception as exc:  # NGSolve raises plain exceptions
        raise StageError(f"inflate: the linear buckling mode for the imperfection failed: {exc}") from None
    out = []
    for mode_vec in full:
        vert = mode_vec[space.vertex_dofs]
        scale = float(np.linalg.norm(vert, axis=1).max()) or 1.0
        flat = vert.ravel()
        out.append(mode_vec * (1.0 / (scale if flat[int(np.argmax(np.abs(flat)))] > 0 else -scale)))
    return out, [float(lam[m]) for m in keep], shift_mpa


def _vertex_max(space: SolidSpace, vec: np.ndarray) -> float:
    """The largest |u| at the mesh vertices of a coefficient vector of ``space``."""
    return float(np.linalg.norm(vec[space.vertex_dofs], axis=1).max())


def _displacement_field(space: SolidSpace, vec: np.ndarray) -> ngs.GridFunction:
    """The displacement part of a coefficient vector of ``space`` as a (non-periodic) VectorH1
    field on the body's mesh (what ``Mesh.SetDeformation`` takes)."""
    mode = ngs.GridFunction(space.fes)
    mode.vec.FV().NumPy()[:] = vec
    body = space.body
    field_ = ngs.GridFunction(ngs.VectorH1(body.mesh, order=body.order))
    field_.Set(mode.components[0])
    return field_


def mode1_imperfection(space: SolidSpace, p_an_mpa: float) -> tuple[ngs.GridFunction, float, float]:
    """Linear buckling mode 1 (:func:`buckling_modes`) as a field: (field, its pcr in MPa, the shift)."""
    vecs, pcrs, shift_mpa = buckling_modes(space, p_an_mpa, 1)
    return _displacement_field(space, vecs[0]), pcrs[0], shift_mpa


def seed_modes(pcrs_mpa: list[float], lobes: list[int], window_frac: float) -> list[int]:
    """Which modes make the seed: mode 1, and the lowest mode of each other lobe count whose pcr
    lies within ``window_frac`` of mode 1's (``pcrs_mpa`` ascending, ``lobes`` their n)."""
    chosen = [0]
    for m in range(1, len(pcrs_mpa)):
        if pcrs_mpa[m] > (1.0 + window_frac) * pcrs_mpa[0]:
            break
        if lobes[m] not in {lobes[c] for c in chosen}:
            chosen.append(m)
    return chosen


def seed_shape(modes: list[dict]) -> str:
    """The seed's modes in words (``modes``: :func:`seed_imperfection`'s ``modes``)."""
    if len(modes) == 1:
        return f"linear buckling mode {modes[0]['mode']} of the solid model (follower load)"
    named = [f"{m['mode']} (n = {m['n']})" for m in modes]
    listed = f"{', '.join(named[:-1])} and {named[-1]}"
    return f"the sum of linear buckling modes {listed} of the solid model (follower load)"


def seed_imperfection(
    space: SolidSpace, p_an_mpa: float, d: float, window_frac: float = SEED_WINDOW
) -> tuple[ngs.GridFunction, dict]:
    """The imperfection's shape: the sum of the modes :func:`seed_modes` picks among the
    2 x cells + SEED_EXTRA lowest (each with max |u| = 1), scaled so that max |u| = 1 at the
    vertices again. ``window_frac`` 0: mode 1 alone (one mode solved). Returns (field, a
    description: each chosen mode's number, pcr in kPa and lobes, and all solved modes' pcr and
    lobes)."""
    body = space.body
    read = cell_reader(body, d)
    k = 2 * body.geometry.rows * body.geometry.cols + SEED_EXTRA if window_frac > 0 else 1
    vecs, pcrs, _ = buckling_modes(space, p_an_mpa, k)
    lobes = [lobes_of(read(v[space.vertex_dofs])) for v in vecs]
    chosen = seed_modes(pcrs, lobes, window_frac)
    total = sum((vecs[m] for m in chosen[1:]), vecs[chosen[0]])
    seed = _displacement_field(space, total * (1.0 / _vertex_max(space, total)))
    info = {
        "window": window_frac,
        "modes": [{"mode": m + 1, "pcr_kpa": 1000.0 * pcrs[m], "n": lobes[m]} for m in chosen],
        "spectrum": [{"pcr_kpa": 1000.0 * q, "n": n} for q, n in zip(pcrs, lobes, strict=True)],
    }
    return seed, info


StepCallback = Callable[[int, PathPoint, InflationProblem], None]


def inflate(
    design: Design,
    fidelity: str = "coarse",
    periodic: bool = False,
    to_volume_mm3: float | None = None,
    to_pressure_mpa: float | None = None,
    imperfection_h: float = IMPERFECTION_H,
    step_scale: float = 1.0,
    on_step: StepCallback | None = None,
    body: SolidMesh | None = None,
    stop_at_pcr: bool = False,
    seed_window: float = SEED_WINDOW,
    jump: bool = True,
    interruptible: bool = False,
) -> InflationResult:
    """Inflate ``design`` by prescribed cavity volume changes until ``to_volume_mm3`` (default:
    twice the linear volume change at the analytical pcr) or until the pressure reaches
    ``to_pressure_mpa``. ``imperfection_h``: amplitude of the imperfection as a fraction of the
    thinnest wall h (0: none), its shape :func:`seed_imperfection`'s with ``seed_window`` (0:
    mode 1 alone); ``step_scale`` multiplies every step size (0.5 halves them);
    ``on_step(k, point, problem)`` is called after every converged state, the reference first;
    ``stop_at_pcr``: end the path as soon as the pcr rule reads a buckle, the pressure fallen DROP
    below a maximum or the volume turned back (the ``maximum`` or ``snap-back`` rule), wherever
    ``to_volume_mm3`` lies; ``jump``: jump each snap-back at fixed volume
    (:func:`jump_at_fixed_volume`; without it, or without an imperfection, the path follows the
    unstable branches until it comes back past the turn's volume, or stops after SNAP_STEPS).

    A step that fails at the smallest step size ends the path: ``stopped`` says where, the
    points so far are kept (the caller decides whether that is an error). With
    ``interruptible``, so does Ctrl-C or SIGTERM (a KeyboardInterrupt) once the path has begun:
    the converged states so far are read as a finished path would be (pcr, pattern, pores), and
    ``interrupted`` holds the signal's number; an interrupt before the path, or while the states
    are read, propagates."""
    t0 = time.perf_counter()
    times: dict[str, float] = {}
    cell_pcrs = [c.buckling.pcr_mpa for c in predict(design)]  # analytical, MPa
    p_an = min(cell_pcrs)
    if body is None:
        check_size(design, "solid", fidelity, periodic)  # refused before the mesh is made
    with progress.step(f"mesh the body ({fidelity}{', periodic 2x2 cell' if periodic else ''})"):
        body = body or mesh_body(design, fidelity, periodic)
    mat = design.material
    space = solid_space(body, mat.E_mpa, mat.nu, periodic=periodic)
    check_size(design, "solid", fidelity, periodic, exact=space.fes.ndof)  # and before any assembly
    times["mesh"] = time.perf_counter() - t0
    h_min = min(h for row in design.h for h in row)
    imperfection = {"shape": "none", "amplitude_h": 0.0, "amplitude_mm": 0.0}
    deformation = None
    if imperfection_h > 0:
        t1 = time.perf_counter()
        what = "mode 1" if seed_window == 0 else "the lowest modes"
        with progress.step(f"linear buckling: {what} for the imperfection ({space.fes.ndof} dofs)"):
            deformation, seed_info = seed_imperfection(space, p_an, design.d, seed_window)
        deformation.vec.data *= imperfection_h * h_min
        body.mesh.SetDeformation(deformation)
        modes = seed_info["modes"]
        imperfection = {
            "shape": seed_shape(modes),
            "amplitude_h": imperfection_h,
            "amplitude_mm": imperfection_h * h_min,
            "mode1_pcr_kpa": modes[0]["pcr_kpa"],
            "seed": seed_info,
        }
        times["imperfection"] = time.perf_counter() - t1
    try:
        problem = build_problem(space, deformation)
        problem.p_scale_mpa = p_an
        t1 = time.perf_counter()
        with progress.step("linear compliance dV/dp"):
            compliance = linear_compliance(problem)
        times["linear"] = time.perf_counter() - t1
        if not compliance > 0:
            raise StageError(
                f"inflate: the linear compliance dV/dp = {compliance:.4g} mm^3/MPa is not positive"
            )
        dv_ref = compliance * p_an  # linear volume change at the analytical pcr
        if to_pressure_mpa is not None:
            dv_end = 10.0 * compliance * to_pressure_mpa  # a cap: the pressure is reached well before
        else:
            dv_end = to_volume_mm3 if to_volume_mm3 is not None else 2.0 * dv_ref
        result = InflationResult(
            design.name,
            "periodic 2x2 cell" if periodic else "side walls fixed",
            fidelity,
            int(sum(space.free)),
            problem.v0_mm3,
            compliance,
            imperfection,
        )
        result.design_key = design.inflation_key()
        t_path = time.perf_counter()
        # the periodic cell has one wall (its design's cell (0, 0)): one buckling pressure
        unit = step_units([p_an] if periodic else cell_pcrs, compliance * step_scale)
        jumper = None
        if jump and deformation is not None:

            def jumper(top: int, turn, after) -> str | None:
                return jump_at_fixed_volume(problem, result, top, turn, after)

        try:
            trace_path(problem, result, unit, dv_end, to_pressure_mpa, on_step, stop_at_pcr, jumper)
        except KeyboardInterrupt as exc:
            if not interruptible or not result.points:
                raise
            _interrupted(result, getattr(exc, "signum", signal.SIGINT))
        times["path"] = time.perf_counter() - t_path
        imperfect = np.zeros((body.mesh.nv, 3))  # the imperfection at the vertices (mm)
        if deformation is not None:
            imperfect = deformation.vec.FV().NumPy()[vertex_dofs(deformation.space, body.mesh.nv)]
    finally:
        if deformation is not None:
            body.mesh.UnsetDeformation()
    if deformation is not None:  # which mode seeded the path: its cells' lobes at mid-height
        seed = cells_of(body, design.d, imperfect)
        result.imperfection["pattern"] = classify(seed)
        result.imperfection["cells_n"] = [c.n for c in seed]
    read_snaps(result)
    read_pores(result, body, design, imperfect)
    p = np.array([pt.p_mpa for pt in result.points])
    dv = np.array([pt.dv_mm3 for pt in result.points])
    result.pcr = read_pcr(dv, p)
    if result.pcr.p_mpa is None:
        result.notes.append(f"pcr: {result.pcr.why}")
    else:
        read_pattern(result, body, design.d)
    times["total"] = time.perf_counter() - t0
    result.timings_s = times
    return result


def _interrupted(result: InflationResult, signum: int) -> None:
    """The path was interrupted (Ctrl-C or SIGTERM): say where, and close a jump it was in."""
    interrupts.mark_reported()  # handled here: the result says so, and the command reports it
    result.interrupted = int(signum)
    last = result.points[-1]
    name = "SIGTERM" if signum == signal.SIGTERM else "Ctrl-C"
    result.stopped = (
        f"interrupted ({name}) after {len(result.points) - 1} steps, at dV = {last.dv_mm3:.1f} mm^3 "
        f"({last.dv_mm3 / 1000:.4f} ml), p = {last.p_kpa:.4f} kPa"
    )
    open_jump = result.jumps and not {"failed", "p_to_kpa"} & result.jumps[-1].keys()
    if open_jump:
        result.jumps[-1]["failed"] = f"interrupted ({name}) during the jump"


def read_pattern(result: InflationResult, body: SolidMesh, d: float) -> None:
    """The post-buckling pattern and each cell's lobe count (:mod:`sponge_fab.solve.modes`, from
    the displacement at mid-height) at the first state of the volume-controlled path
    (:func:`volume_controlled`: not on a branch the experiment jumps over) whose volume change is
    at least PATTERN_VOLUME x that at pcr. If the path ends before, the pattern is read at the last
    state of the volume-controlled path, which is the path's last state unless the path ends on
    branches unstable under volume control (after a snap-back it did not pass); a note says so."""
    pcr = result.pcr
    if pcr is None or pcr.dv_mm3 is None:
        return
    keep = volume_controlled(result.points)
    target = PATTERN_VOLUME * pcr.dv_mm3
    after = [k for k, pt in enumerate(result.points) if keep[k] and pt.dv_mm3 >= target]
    k = after[0] if after else int(np.flatnonzero(keep)[-1])
    result.cells = cells_of(body, d, result.states[k])
    result.pattern = classify(result.cells)
    result.pattern_at = result.points[k]
    if not after:
        where = f"dV = {result.points[k].dv_mm3:.1f} mm^3"
        unstable = len(result.points) - 1 - k
        if unstable:
            where = (
                f"state {k}, {where}; the {unstable} state{'s' if unstable > 1 else ''} after it "
                f"lie{'' if unstable > 1 else 's'} on branches the experiment jumps over"
            )
        result.notes.append(
            f"pattern read at the last state of the volume-controlled path ({where}): the path ends "
            f"before {PATTERN_VOLUME} x the volume change at pcr"
        )


def cell_reader(body: SolidMesh, d: float) -> Callable[[np.ndarray], list[CellMode]]:
    """A reader of each cell's lobes (:func:`sponge_fab.solve.modes.cell_modes`) of vertex
    displacements ``u`` (nv, 3) of the reference mesh at mid-height; the mesh's vertices and
    cylinders are looked up once, for any number of fields."""
    points = body.rest_points()
    cylinders = cylinder_vertices(body, d)
    geo = body.geometry
    z_mid = 0.5 * (geo.z_bottom + geo.z_top)

    def read(u: np.ndarray) -> list[CellMode]:
        return cell_modes(points, u, cylinders, z_mid, geo.L)

    return read


def cells_of(body: SolidMesh, d: float, u: np.ndarray) -> list[CellMode]:
    """Each cell's lobes of one vertex displacement ``u`` (nv, 3) (:class:`cell_reader`)."""
    return cell_reader(body, d)(u)


def read_snaps(result: InflationResult) -> None:
    """The jumps of the volume-controlled path (:func:`snaps`) into ``result.snaps``, each with a
    note; and a note if the path ends on a branch the experiment would have jumped over."""
    result.snaps = snaps(result.points)
    for sn in result.snaps:
        if sn.computed:
            result.notes.append(
                f"snap-back at dV = {sn.dv_mm3:.1f} mm^3: the volume turns back after "
                f"{1000 * sn.p_from_mpa:.4f} kPa; the jump at fixed volume was computed (a descent of "
                f"the energy at that volume from the turning state) and lands at {1000 * sn.p_to_mpa:.4f} "
                f"kPa, where the path goes on; the {sn.skipped} state(s) between lie on unstable branches"
            )
            continue
        result.notes.append(
            f"snap-back at dV = {sn.dv_mm3:.1f} mm^3: the volume turns back after "
            f"{1000 * sn.p_from_mpa:.4f} kPa and the path returns to that volume at "
            f"{1000 * sn.p_to_mpa:.4f} kPa, {sn.skipped} states later; under volume control "
            "(the experiment) the body jumps between the two at fixed volume, and those states lie on "
            "unstable branches (pv.csv: volume_controlled = 0)"
        )
    keep = volume_controlled(result.points)
    if not keep[-1]:
        top = max(range(len(result.points)), key=lambda k: result.points[k].dv_mm3)
        result.notes.append(
            f"the path ends on a branch that is unstable under volume control: the volume turned back "
            f"after dV = {result.points[top].dv_mm3:.1f} mm^3 and did not return to it"
        )


def vertex_dofs(fes: ngs.FESpace, nv: int) -> np.ndarray:
    """(nv, 3) dof numbers of a vector H1 space's values at the mesh vertices."""
    return np.array([fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, v))[:3] for v in range(nv)], dtype=int)


def read_pores(result: InflationResult, body: SolidMesh, design: Design, imperfect: np.ndarray) -> None:
    """Each pore's mid-height section at every state (:mod:`sponge_fab.solve.pores`) and, for the
    cells whose ``actuation.object_diameter`` is given, the contact onset along the
    volume-controlled path (:func:`volume_controlled`; across a jump it is interpolated between
    the state before and the one after it). The periodic cell's
    four pores all take the object of the design's cell (0, 0), as they take its wall."""
    mesh = body.mesh
    geo = body.geometry
    rest = body.rest_points()  # the perfect shape
    z_mid = 0.5 * (geo.z_bottom + geo.z_top)
    names = mesh.GetBoundaries()
    faces: dict[str, list[list[int]]] = {}
    for el in mesh.Elements(ngs.BND):
        if names[el.index].startswith("pore_"):
            faces.setdefault(names[el.index], []).append([v.nr for v in el.vertices])
    p_kpa = np.array([pt.p_kpa for pt in result.points])
    keep = volume_controlled(result.points)  # the onset is read along the experiment's path
    act = design.actuation
    periodic = result.supports.startswith("periodic")
    for i, j, cx, cy, _ in cylinder_vertices(body, design.d, face="pore"):
        cut = plane_cut(np.array(faces[f"pore_{i}_{j}"]), rest, z_mid, cx, cy)
        if len(cut.t) < 3:
            result.notes.append(
                f"pore ({i}, {j}): its face's mesh crosses mid-height in {len(cut.t)} edges; no widths"
            )
            continue
        radius = design.R - 0.5 * design.h[0 if periodic else i][0 if periodic else j]
        result.pores[(i, j)] = [pore_section(cut, rest, imperfect + u, cx, cy, radius) for u in result.states]
        size = None if act is None else act.object_mm(*((0, 0) if periodic else (i, j)))
        if size is not None:
            inscribed = np.array([s.inscribed_mm for s in result.pores[(i, j)]])
            result.objects[(i, j)] = (size, contact_onset(p_kpa[keep], inscribed[keep], size))


def _buckled(points: list[PathPoint]) -> str | None:
    """The pcr rule that has read a buckle on the path so far: ``maximum`` (the pressure has fallen
    DROP below a peak) or ``snap-back`` (the volume has turned back); None before either."""
    p = np.array([pt.p_mpa for pt in points])
    rule = read_pcr(np.array([pt.dv_mm3 for pt in points]), p).rule
    return rule if rule in ("maximum", "snap-back") else None


def step_units(pcrs_mpa: list[float], compliance_mm3_per_mpa: float) -> Callable[[float], float]:
    """The volume unit of the path's step sizes at a pressure (MPa -> mm^3): the linear volume
    change at the next buckling pressure to come, the lowest of ``pcrs_mpa`` (the cells' analytical
    pcr) above ``p / LATER_BUCKLE`` (the highest once all lie below). A design with one wall gets
    one unit; one whose thick cells buckle far above its thin ones takes steps sized to the thick
    cells' buckling once the thin ones are well past theirs, not 100s of steps sized to the thin."""
    ordered = sorted(pcrs_mpa)

    def unit(p_mpa: float) -> float:
        nxt = next((q for q in ordered if q > p_mpa / LATER_BUCKLE), ordered[-1])
        return compliance_mm3_per_mpa * nxt

    return unit


def _extrapolation(gaps: list[float], t: float) -> list[float]:
    """Lagrange weights of the polynomial through the last ``len(gaps) + 1`` states, at path
    distances 0 (the last), ``-gaps[0]``, ``-(gaps[0] + gaps[1])``, ..., evaluated at ``t``: the
    predictor of the next state (one gap: the secant; two: the quadratic)."""
    nodes = [0.0]
    for gap in gaps:
        nodes.append(nodes[-1] - gap)
    return [
        math.prod((t - xj) / (xi - xj) for j, xj in enumerate(nodes) if j != i) for i, xi in enumerate(nodes)
    ]


def jump_at_fixed_volume(
    problem: InflationProblem, result: InflationResult, top: int, turn, after
) -> str | None:
    """The jump the experiment makes at a snap-back, at the volume of state ``top`` (the largest so
    far: ``turn``, its coefficients; ``after``, the next state's, on the unstable branch).

    There the only equilibrium close by is the turning state itself, so Newton at that volume
    cannot leave it. The jump descends the energy at that volume instead, in stages
    (:func:`_descend`): the first along the path's direction past the turn (the unit
    displacement part of ``after - turn``, where the buckle grows). A stage ends in an
    equilibrium at the volume; it is a rest state only if the tangent at fixed volume has no
    negative eigenvalue (:func:`tangent_modes`). Where it has one (a saddle: the descent met a
    second instability), the next stage descends from there along that eigenvalue's mode, up to
    JUMP_STAGES stages. The rest state must also lie JUMP_DISTINCT from the turning state. Leaves
    ``problem`` at it and returns None; or restores ``turn`` and returns why it failed. Each jump
    goes to ``result.jumps``, with every stage's amplitudes, slopes and eigenvalues."""
    t0 = time.perf_counter()
    st = problem.state
    point = result.points[top]
    dv_target = point.dv_mm3
    log: dict = {
        "dv_mm3": dv_target,
        "p_from_kpa": point.p_kpa,
        "method": "fixed-volume descent",
        "stages": [],
    }
    result.jumps.append(log)
    phi = st.vec.CreateVector()
    u_dofs = problem.u_dofs
    assert u_dofs is not None
    unit = _direction(phi, after, turn, u_dofs)  # the path's last step (coefficient norm)
    why = None if unit > 0 else "the path's step past the turn has no displacement"
    st.vec.data = turn
    problem.pressure.Set(point.p_mpa)
    u_top = turn.FV().NumPy() * u_dofs
    with progress.step(f"jump at fixed volume, dV {dv_target:.1f} mm3 (from {point.p_kpa:.4f} kPa)"):
        while why is None:
            stage: dict = {}
            log["stages"].append(stage)
            why = _descend(problem, dv_target, phi, unit, stage)
            if why is not None:
                break
            values, modes = tangent_modes(problem)
            u = st.vec.FV().NumPy() * u_dofs
            moved = float(np.linalg.norm(u - u_top)) / max(float(np.linalg.norm(u_top)), 1e-30)
            stage.update(p_kpa=1000.0 * problem.p_mpa, distance=moved, fixed_volume_eigenvalues=values)
            progress.note(
                f"  stage {len(log['stages'])}: at rest? {1000 * problem.p_mpa:.4f} kPa, |du| / |u| = "
                f"{moved:.3f} from the turn, eigenvalues at fixed volume "
                + ", ".join(f"{v:.3g}" for v in values)
            )
            if values[0] > 0:
                if moved < JUMP_DISTINCT:
                    why = f"the descent came back to the turning state (|du| / |u| = {moved:.3f})"
                log["distance"] = moved
                break
            if len(log["stages"]) == JUMP_STAGES:
                why = (
                    f"after {JUMP_STAGES} descent{'s' if JUMP_STAGES > 1 else ''} the state is still "
                    f"unstable at fixed volume (lowest "
                    f"eigenvalue {values[0]:.3g})"
                )
                break
            # a saddle: descend along its unstable mode, onwards (away from the turn)
            mode = modes[0]
            sign = 1.0 if float(mode @ (u - u_top)) >= 0 else -1.0
            phi.FV().NumPy()[:] = sign * mode
    log["amplitude_steps"] = sum(len(sg["amplitudes"]) - 1 for sg in log["stages"])
    log["time_s"] = time.perf_counter() - t0
    if why is not None:
        st.vec.data = turn
        problem.pressure.Set(point.p_mpa)
        log["failed"] = why
        return why
    log["p_to_kpa"] = 1000.0 * problem.p_mpa
    return None


def _descend(problem: InflationProblem, dv_target: float, phi, unit: float, log: dict) -> str | None:
    """One stage of a jump: from the problem's state, a descent of the energy at volume change
    ``dv_target`` starting along ``phi`` (a unit displacement direction), through constrained
    states: under a generalised load ``lam load`` the amplitude along the descent's own last
    secant (first ``phi``) is prescribed, and ``lam``, the energy's slope along ``load`` (negative
    while the energy falls), is its Lagrange multiplier (:func:`_constrained_newton`). The load
    turns with the secant (each step descends along the direction the last one took), as long as
    Newton can follow: turning it changes the family of states, and where a step fails at every
    size down to JUMP_MIN x ``unit`` the load is held from then on at that of the last converged
    state, whose equilibrium it is (``log["load_held_at"]``: the amplitude). Steps start at
    JUMP_FIRST x ``unit``, grow by GROW after a converged one up to JUMP_MAX x ``unit`` and are
    halved on failure. When ``lam`` turns positive again (past the energy's valley), regula falsi
    finds the valley's bottom (:func:`_valley`) and Newton at the volume alone the equilibrium
    there. Leaves the problem at it and returns None, or returns why not (the state is then
    undefined). ``log`` gets the amplitudes, slopes and valley guesses."""
    st = problem.state
    load, held, normal, ref = (st.vec.CreateVector() for _ in range(4))
    load.data, held.data, normal.data = phi, phi, phi
    u_dofs = problem.u_dofs
    assert u_dofs is not None
    s, lam, ds = 0.0, 0.0, JUMP_FIRST * unit
    turning = True
    history: list[tuple[float, float]] = [(0.0, 0.0)]  # (amplitude s, energy slope lam)
    why = None
    while True:
        if len(history) > JUMP_STEPS:
            why = f"the energy did not level off within {JUMP_STEPS} steps"
            break
        ref.data = st.vec
        p_saved = problem.p_mpa
        st.vec.data += ds * normal  # the predictor: the last state moved along the secant
        ok, lam_new = _constrained_newton(problem, dv_target, load, normal, ref, ds, lam)
        if not ok:
            st.vec.data = ref
            problem.pressure.Set(p_saved)
            ds /= 2
            if ds < JUMP_MIN * unit and turning:  # hold the load of the last state from now on
                turning = False
                load.data = held
                ds = JUMP_FIRST * unit
                log["load_held_at"] = s
            elif ds < JUMP_MIN * unit:
                why = f"Newton did not converge {s:.3g} mm (coefficient norm) along the descent"
                break
            continue
        s, lam = s + ds, lam_new
        history.append((s, lam))
        held.data = load  # the load the present state is in equilibrium with
        progress.note(
            f"  {s:.3g} mm along the descent, energy slope {lam:.3g} N, p {1000 * problem.p_mpa:.4f} kPa"
        )
        if lam > 0 and any(h[1] < 0 for h in history):
            break  # past the valley
        if lam > 0 and len(history) > JUMP_UPHILL:
            why = "the energy rises along the descent's direction"
            break
        _direction(normal, st.vec, ref, u_dofs)
        if turning:
            load.data = normal
        ds = min(ds * GROW, JUMP_MAX * unit)
    if why is None:  # the valley lies between the last two amplitudes
        _valley(problem, dv_target, load, normal, ref, ds, history[-2][1], lam, log)
        if not newton(problem, dv_target)[0]:  # at rest in it: the volume alone
            why = "Newton at fixed volume did not converge from the bottom of the energy's valley"
    log["amplitudes"] = [h[0] for h in history]
    log["energy_slopes"] = [h[1] for h in history]
    return why


def tangent_modes(
    problem: InflationProblem,
    k: int = 4,
    fixed_volume: bool = True,
    refactorise: bool = True,
    tol: float = 1e-5,
) -> tuple[list[float], list]:
    """The ``k`` eigenvalues nearest zero of the condensed tangent at the problem's state, on the
    displacement coefficients (Euclidean metric: their signs, not their sizes, carry over to the
    mass metric), ascending, and their unit modes (full coefficient vectors, numpy). With
    ``fixed_volume`` the tangent is restricted to the displacements that keep the volume
    (``dV/du . du = 0``): the Hessian of the energy at fixed volume, whose lowest eigenvalue is
    positive at a state the experiment can rest in. By Lanczos (ARPACK) on the tangent's inverse
    through the problem's factorisation, refactorised here unless ``refactorise`` is False (a
    second call at the same state); ``tol``: ARPACK's relative accuracy of the eigenvalues (the
    modes' residuals are larger: 7e-3 of the eigenvalue at 1e-5 on the tiny test cell); the start
    vector is seeded, so a run repeats; a negative eigenvalue far from zero (larger
    in size than the k nearest) would be missed: near a snap-back the unstable ones are small."""
    fact = _Factorisation(problem)
    if refactorise or not fact.ready:
        fact.refresh()
    st, ud, mask = problem.state, problem.u_dofs, problem.mask
    assert ud is not None
    x, y, b, kb = (st.vec.CreateVector() for _ in range(4))
    with ngs.TaskManager():
        problem.volume_form.Apply(st.vec, b)
    b.FV().NumPy()[~mask] = 0.0
    fact.solve(b, kb)
    bn, kbn = b.FV().NumPy().copy(), kb.FV().NumPy().copy()
    kbn[~mask] = 0.0
    btkb = float(bn @ kbn)

    def apply(v: np.ndarray) -> np.ndarray:
        x.FV().NumPy()[:] = 0.0
        x.FV().NumPy()[ud] = v
        fact.solve(x, y)
        out = y.FV().NumPy().copy()
        out[~mask] = 0.0
        if fixed_volume:  # the bordered system's displacement block
            out -= kbn * (float(bn @ out) / btkb)
        return out[ud]

    n = int(ud.sum())
    op = LinearOperator((n, n), matvec=apply, dtype=float)
    start = np.random.default_rng(0).standard_normal(n)  # ARPACK's own start is random: runs would differ
    inverse, vectors = eigsh(op, k=k, which="LM", tol=tol, maxiter=500, v0=start)
    order = np.argsort(1.0 / inverse)
    modes = []
    for i in order:
        full = np.zeros(problem.state.vec.size)
        full[ud] = vectors[:, i]
        modes.append(full / np.linalg.norm(full))
    return [1.0 / float(inverse[i]) for i in order], modes


def _valley(
    problem: InflationProblem,
    dv_target: float,
    phi,
    normal,
    ref,
    ds: float,
    lam_lo: float,
    lam_hi: float,
    log: dict,
) -> None:
    """The bottom of the energy's valley on the last step of a jump (from ``ref``, amplitude 0
    along ``phi``, slope ``lam_lo`` < 0, to the present state, amplitude ``ds``, slope ``lam_hi`` >
    0): regula falsi on the amplitude, each guess solved with the constraint, until the slope is
    JUMP_FLAT of the larger end's or JUMP_BRACKET guesses are spent. Leaves the state at the last
    converged guess (the step's end if none converged)."""
    st = problem.state
    lo, hi = ref.CreateVector(), st.vec.CreateVector()
    lo.data, hi.data = ref, st.vec
    a, b = (0.0, lam_lo), (ds, lam_hi)
    scale = max(-lam_lo, lam_hi)
    p_hi = problem.p_mpa
    tries = []
    side = 0  # Illinois: the end kept twice in a row has its slope halved
    for _ in range(JUMP_BRACKET):
        t = a[0] + (b[0] - a[0]) * (-a[1]) / (b[1] - a[1])
        w = (t - a[0]) / (b[0] - a[0])
        st.vec.data = (1.0 - w) * lo + w * hi
        ok, lam_t = _constrained_newton(problem, dv_target, phi, normal, ref, t, a[1] + w * (b[1] - a[1]))
        tries.append((t, lam_t if ok else None))
        if not ok:
            st.vec.data = hi
            problem.pressure.Set(p_hi)
            break
        if lam_t < 0:
            a = (t, lam_t)
            lo.data = st.vec
            if side < 0:
                b = (b[0], b[1] / 2)
            side = -1
        else:
            b = (t, lam_t)
            hi.data = st.vec
            p_hi = problem.p_mpa
            if side > 0:
                a = (a[0], a[1] / 2)
            side = 1
        if abs(lam_t) <= JUMP_FLAT * scale:
            break
    log["valley"] = tries


def _direction(out, a, b, u_dofs: np.ndarray) -> float:
    """``out`` = the unit displacement part of ``a - b`` (coefficient norm); returns its length."""
    diff = (a.FV().NumPy() - b.FV().NumPy()) * u_dofs
    length = float(np.linalg.norm(diff))
    out.FV().NumPy()[:] = diff / length if length > 0 else 0.0
    return length


def _constrained_newton(
    problem: InflationProblem, dv_target: float, phi, normal, u_ref, s: float, lam: float
):
    """Newton for an equilibrium at volume change ``dv_target`` (mm^3) under a generalised load
    ``lam phi`` (the residual is that of the energy minus ``lam phi``: ``lam`` is the energy's
    slope along ``phi``), with the amplitude ``normal . (u - u_ref) = s`` prescribed (``lam`` its
    multiplier): three solves with one factorisation per iteration, updates damped until the merit
    falls. A state solved for one ``phi`` is not an equilibrium under another: a caller that
    turns ``phi`` between steps (:func:`_descend`) changes the family. Returns (converged, lam)."""
    st = problem.state
    fact = _Factorisation(problem)
    res, b, y1, y2, y3, base = (st.vec.CreateVector() for _ in range(6))
    phi_np = phi.FV().NumPy()
    normal_np = normal.FV().NumPy()
    ref_np = u_ref.FV().NumPy()

    def residual():
        with ngs.TaskManager():
            problem.energy.Apply(st.vec, res)
            problem.volume_form.Apply(st.vec, b)
        r = res.FV().NumPy()
        r -= lam_now[0] * phi_np
        r[~problem.mask] = 0.0
        b.FV().NumPy()[~problem.mask] = 0.0
        cv = problem.volume() - problem.v0_mm3 - dv_target
        ca = float(normal_np @ (st.vec.FV().NumPy() - ref_np)) - s
        r_norm, b_norm = float(np.linalg.norm(r)), float(np.linalg.norm(b.FV().NumPy()))
        weight = b_norm / problem.compliance_mm3_per_mpa
        merit = r_norm + abs(cv) * weight + abs(ca) * weight / problem.u_per_volume
        return (merit if math.isfinite(merit) else math.inf), r_norm, cv, ca, b_norm

    lam_now = [lam]
    merit, r_norm, cv, ca, b_norm = residual()
    merits = [merit]
    for _ in range(MAX_ITER):
        if (
            r_norm <= RES_TOL * problem.p_scale_mpa * b_norm
            and abs(cv) <= VOL_TOL * problem.v0_mm3
            and abs(ca) <= VOL_TOL * problem.v0_mm3 * problem.u_per_volume
        ):
            return True, lam_now[0]
        if len(merits) > STALL_ITER and merit > 0.5 * merits[-1 - STALL_ITER]:
            return False, lam  # not halved over STALL_ITER iterations (each a factorisation)
        fact.refresh()
        fact.solve(res, y1)
        y1.data *= -1.0
        fact.solve(b, y2)
        fact.solve(phi, y3)
        for y in (y1, y2, y3):
            y.FV().NumPy()[~problem.mask] = 0.0
        bn, y1n, y2n, y3n = b.FV().NumPy(), y1.FV().NumPy(), y2.FV().NumPy(), y3.FV().NumPy()
        mat = np.array([[bn @ y2n, bn @ y3n], [normal_np @ y2n, normal_np @ y3n]])
        rhs = np.array([-cv - bn @ y1n, -ca - normal_np @ y1n])
        try:
            dp, dlam = np.linalg.solve(mat, rhs)
        except np.linalg.LinAlgError:
            return False, lam
        y1.data += float(dp) * y2
        y1.data += float(dlam) * y3
        base.data = st.vec
        p0, lam0, alpha = problem.p_mpa, lam_now[0], 1.0
        for _ in range(LINE_SEARCH + 1):
            st.vec.data = base + alpha * y1
            problem.pressure.Set(p0 + alpha * float(dp))
            lam_now[0] = lam0 + alpha * float(dlam)
            trial = residual()
            if trial[0] < merit:
                break
            alpha /= 2
        else:
            st.vec.data = base
            problem.pressure.Set(p0)
            return False, lam
        merit, r_norm, cv, ca, b_norm = trial
        merits.append(merit)
    return False, lam


def trace_path(
    problem: InflationProblem,
    result: InflationResult,
    step_unit: Callable[[float], float],
    dv_end: float,
    to_pressure_mpa: float | None,
    on_step: StepCallback | None,
    stop_at_pcr: bool = False,
    jump: Callable[[int, ngs.BaseVector, ngs.BaseVector], str | None] | None = None,
) -> None:
    """Follow the path from the reference state to ``dv_end`` (mm^3), appending to
    ``result.points``. The first step is volume controlled, every later one a pseudo-arc-length
    step (:class:`Constraint`) in the norm ``|du|^2 / |u1|^2 + dV^2 + (dp C)^2`` (C the linear
    compliance, u1 the linear displacement per unit volume: the three parts are equal on the
    linear branch); it follows the path also where the volume turns back (a snap-back). Step
    sizes are the module's fractions of ``step_unit(p)`` (mm^3, :func:`step_units`; p the
    pressure of the last state; the smallest step is that of the reference state's unit). Stops
    early when the pressure reaches ``to_pressure_mpa``, after a pressure maximum or a snap-back
    with ``stop_at_pcr``, when a step fails at the smallest size, or when after a snap-back (the
    volume turns back) SNAP_STEPS states have passed without the path getting past its largest
    volume again (:func:`volume_controlled`; ``result.stopped`` says
    where). With ``jump`` (``jump(k, turn, after)``: :func:`jump_at_fixed_volume` from state k
    and its coefficients, ``after`` the next state's), a snap-back is jumped at fixed volume as
    soon as the volume turns back, and the path goes on from the state it landed on; a failed
    jump is a note, and the path goes on along the unstable branches."""

    def record(point: PathPoint) -> None:  # a converged state, at the problem's state
        result.points.append(point)
        result.states.append(problem.vertex_displacement())
        if on_step:
            on_step(len(result.points) - 1, point, problem)

    record(PathPoint(0.0, 0.0, 0, 0, 0.0))
    unit0 = step_unit(0.0)
    ds, min_ds = FIRST_STEP * unit0, MIN_STEP * unit0
    k = 1.0 / result.compliance_mm3_per_mpa
    # the last (up to) three converged states, newest first, and the path distance between the
    # second and the third (that between the first two is the step's chord)
    states = [problem.state.vec.CreateVector()]
    states[0].data = problem.state.vec
    older_gap: list[float] = []
    last_dir: tuple[float, float] | None = None
    while result.points[-1].dv_mm3 < dv_end * (1 - 1e-9):
        if len(result.points) > MAX_STEPS:
            result.stopped = (
                f"the step cap ({MAX_STEPS} steps) was reached at dV = {result.points[-1].dv_mm3:.1f} mm^3"
            )
            return
        last = result.points[-1]
        gaps: list[float] = []  # the predictor's path distances, newest first
        if len(states) == 1:
            constraint = Constraint.volume(min(last.dv_mm3 + ds, dv_end))
        else:
            before = result.points[-2]
            du = (states[0].FV().NumPy() - states[1].FV().NumPy()) * problem.u_dofs
            su = float(np.linalg.norm(du)) / problem.u_per_volume
            sv, sp = last.dv_mm3 - before.dv_mm3, (last.p_mpa - before.p_mpa) / k
            chord = math.sqrt(su * su + sv * sv + sp * sp)
            tv, tp = sv / chord, sp / chord
            if tv > 0.5 and last.dv_mm3 + ds * tv >= dv_end:  # the last step lands on dv_end
                ds = (dv_end - last.dv_mm3) / tv
                constraint = Constraint.volume(dv_end)
            else:
                wu = 1.0 / problem.u_per_volume
                tu = du * (wu / chord)
                constraint = Constraint(
                    tv, tp, last.dv_mm3, last.p_mpa, ds, k, wu, tu, states[0].FV().NumPy().copy()
                )
            gaps = [chord, *older_gap]
        label = f"step {len(result.points)}: from dV {last.dv_mm3:.1f} mm3, p {last.p_kpa:.4f} kPa"
        with progress.step(label):
            weights = _extrapolation(gaps, ds)  # the predictor ([1] at the first step)
            problem.state.vec.data = weights[0] * states[0]
            for wk, vec in zip(weights[1:], states[1:], strict=True):
                problem.state.vec.data += wk * vec
            ps = [pt.p_mpa for pt in result.points[-1 : -len(weights) - 1 : -1]]
            problem.pressure.Set(sum(wk * pk for wk, pk in zip(weights, ps, strict=True)))
            try:
                ok, iters, nfact = newton(problem, constraint)
            except Exception as exc:  # NGSolve raises plain exceptions (a singular factorisation)
                ok, iters, nfact, failure = False, 0, 0, f"; the last attempt raised: {exc}"
            else:
                failure = ""
        if not ok:
            problem.state.vec.data = states[0]
            problem.pressure.Set(last.p_mpa)
            if ds / 2 < (min_ds * JUMP_MIN if last.jumped else min_ds):
                result.stopped = (
                    f"Newton did not converge beyond dV = {last.dv_mm3:.1f} mm^3 "
                    f"({last.dv_mm3 / 1000:.4f} ml) at p = {last.p_kpa:.4f} kPa (step {ds:.3g} mm^3 "
                    f"at the smallest size{failure})"
                )
                return
            ds /= 2
            continue
        point = PathPoint(problem.volume() - problem.v0_mm3, problem.p_mpa, iters, nfact, ds)
        progress.note(f"  dV {point.dv_mm3:.1f} mm3, p {point.p_kpa:.4f} kPa, {iters} Newton iterations")
        newest = states.pop() if len(states) == 3 else problem.state.vec.CreateVector()
        newest.data = problem.state.vec
        states.insert(0, newest)
        older_gap = gaps[:1]
        record(point)
        if to_pressure_mpa is not None and point.p_mpa >= to_pressure_mpa:
            return
        keep = volume_controlled(result.points)
        last_on = int(np.flatnonzero(keep)[-1])
        if len(result.points) - 1 - last_on >= SNAP_STEPS:
            top, amp = result.points[last_on], result.imperfection["amplitude_h"]
            result.stopped = (
                f"the volume turns back after dV = {top.dv_mm3:.1f} mm^3 ({top.dv_mm3 / 1000:.4f} ml, "
                f"p = {top.p_kpa:.4f} kPa), a snap-back, and the path did not return past it in "
                f"{SNAP_STEPS} steps on the unstable branches (it wanders among them"
                f"{'; the jump at fixed volume failed: see the notes' if jump is not None else ''}); "
                f"an imperfection larger than {amp:g} h (--imperfection) may smooth the snap"
            )
            return
        buckled = _buckled(result.points) if stop_at_pcr else None
        if buckled:
            after = "pressure maximum" if buckled == "maximum" else "volume turned back (a snap-back)"
            result.notes.append(
                f"the path was stopped after the {after} (--stop-at-pcr), at {point.dv_mm3:.1f} mm^3"
            )
            return
        if jump is not None and last_on == len(result.points) - 2:  # the volume has just turned back
            top = result.points[last_on]
            why = jump(last_on, states[1], states[0])
            if why is None:
                landed = PathPoint(problem.volume() - problem.v0_mm3, problem.p_mpa, 0, 0, 0.0, jumped=True)
                progress.note(
                    f"  jumped at dV {top.dv_mm3:.1f} mm3 from {top.p_kpa:.4f} to {landed.p_kpa:.4f} kPa"
                )
                record(landed)
                states = [states[0]]
                states[0].data = problem.state.vec
                older_gap, last_dir = [], None
                # the first step from it is volume controlled: as long in volume as the step into
                # the turn (the arc length's ds is mostly displacement there: the landed state may
                # lie just short of the next cell's turn)
                ds = max(top.dv_mm3 - result.points[last_on - 1].dv_mm3, min_ds * JUMP_MIN)
                continue
            result.notes.append(
                f"the jump at fixed volume after dV = {top.dv_mm3:.1f} mm^3 ({top.p_kpa:.4f} kPa) "
                f"failed ({why}); the path goes on along the unstable branches"
            )
            progress.note(f"  {result.notes[-1]}")
            problem.state.vec.data = states[0]
            problem.pressure.Set(point.p_mpa)
        sv, sp = point.dv_mm3 - last.dv_mm3, (point.p_mpa - last.p_mpa) / k
        length = math.hypot(sv, sp)
        new_dir = (sv / length, sp / length)  # the turn of the path in the (dV, p / k) plane
        turn = last_dir is not None and new_dir[0] * last_dir[0] + new_dir[1] * last_dir[1] < COS_TURN
        last_dir = new_dir
        if turn:
            ds = max(ds / 2, min_ds)
        elif iters <= EASY_ITER or nfact <= EASY_FACT:
            ds = min(ds * GROW, MAX_STEP * step_unit(point.p_mpa))
    if to_pressure_mpa is not None:
        result.notes.append(
            f"the pressure did not reach {1000 * to_pressure_mpa:.4g} kPa before the volume cap "
            f"dV = {dv_end:.1f} mm^3 (10 x the linear volume at that pressure)"
        )


__all__ = [
    "InflationProblem",
    "InflationResult",
    "PathPoint",
    "Snap",
    "build_problem",
    "inflate",
    "linear_compliance",
    "buckling_modes",
    "mode1_imperfection",
    "seed_imperfection",
    "seed_modes",
    "Constraint",
    "newton",
    "snaps",
    "step_units",
    "trace_path",
    "volume_controlled",
]
