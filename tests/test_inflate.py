"""Nonlinear, volume-controlled inflation (``sponge-fab inflate``): the pcr rule on made-up
paths, the reference cavity volume, the small-inflation slope against the linear solid, the pore
widths on known shapes and on the real mesh, the command's refusals; the path runs are slow
(``-m slow``)."""

from __future__ import annotations

import csv
import json
import math
import os
import runpy
import signal
import subprocess
import sys
import time
from pathlib import Path

import ngsolve as ngs
import numpy as np
import pytest
from typer.testing import CliRunner

from sponge_fab.cli import app
from sponge_fab.design import load_design
from sponge_fab.errors import DesignError
from sponge_fab.geometry.volumes import cavity_volume_mm3
from sponge_fab.mesh.solid import CAVITY, mesh_body
from sponge_fab.solve import pores
from sponge_fab.solve.inflate import (
    VOL_TOL,
    InflationResult,
    PathPoint,
    build_problem,
    inflate,
    linear_compliance,
    newton,
    read_pattern,
    read_pores,
    read_snaps,
    snaps,
    step_units,
    volume_controlled,
)
from sponge_fab.solve.pcr_rule import read_pcr
from sponge_fab.solve.solid import condensed_solve, solid_space, stiffness, unit_pressure_load
from sponge_fab.solve.solid_model import cylinder_vertices


def _cell(templates, L: float):
    """A short periodic cell of paper_L36 (the same wall and card, cylinders ``L`` mm long)."""
    design = load_design(templates / "paper_L36.yaml").replace(L=L)
    body = mesh_body(design, "coarse", periodic=True)
    space = solid_space(body, design.material.E_mpa, design.material.nu, periodic=True)
    return design, body, space


@pytest.fixture(scope="module")
def tiny_cell(templates):
    """L = 6 mm: few elements, for the fast tests."""
    return _cell(templates, 6.0)


@pytest.fixture(scope="module")
def short_cell(templates):
    """L = 12 mm: buckles at about 14 kPa (dV about 45 ml), for the slow path tests."""
    return _cell(templates, 12.0)


# ---- the pcr rule ------------------------------------------------------------------------------


def test_pcr_rule_maximum_is_the_peak_of_a_snap():
    dv = np.linspace(0.0, 2.0, 21)
    p = np.where(dv < 1.0, dv, 1.0 - 0.3 * (dv - 1.0))  # rises to 1 at dV = 1, then falls
    r = read_pcr(dv, p)
    assert r.rule == "maximum"
    # the parabola through the corner and its neighbours overshoots a sharp peak a little
    assert 1.0 <= r.p_mpa < 1.01 and r.dv_mm3 == pytest.approx(1.0, abs=0.05)


def test_pcr_rule_maximum_refines_between_points():
    dv = np.linspace(0.0, 2.0, 11)
    p = 1.0 - (dv - 1.07) ** 2  # a smooth maximum between samples, at 1.07
    r = read_pcr(dv, p)
    assert r.rule == "maximum" and r.dv_mm3 == pytest.approx(1.07, abs=1e-9)
    assert r.p_mpa == pytest.approx(1.0, abs=1e-9)


def test_pcr_rule_knee_of_a_plateau():
    dv = np.linspace(0.0, 2.0, 41)
    p = np.where(dv < 1.0, 2.0 * dv, 2.0 + 0.05 * (dv - 1.0))  # stiff, then nearly flat, no drop
    r = read_pcr(dv, p)
    assert r.rule == "knee"
    assert r.p_mpa == pytest.approx(2.0, rel=1e-9) and r.dv_mm3 == pytest.approx(1.0)


def test_pcr_rule_knee_of_a_gradual_turn():
    """A softening then stiffening path without a maximum (the periodic L25 cell's shape): the
    largest slope drop is at the state dV = 3.5; the knee is where the steepest segment before it
    (2 -> 3, slope 1.1) meets the flattest after it (4 -> 4.5, slope 0.5): 2.05 + 1.1 (V - 2) =
    3.875 + 0.5 (V - 4) at V = 3.375, where the path's pressure is 3.15 + 0.9 x 0.375."""
    dv = np.array([0.0, 1.0, 2.0, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0])
    slopes = [1.0, 1.05, 1.1, 0.9, 0.55, 0.5, 0.55, 0.6]
    p = np.concatenate([[0.0], np.cumsum(np.diff(dv) * slopes)])
    r = read_pcr(dv, p)
    assert r.rule == "knee" and r.dv_mm3 == pytest.approx(3.375)
    assert r.p_mpa == pytest.approx(3.15 + 0.9 * 0.375)


def _smooth_knee(dv: np.ndarray, v0: float = 5.0, width: float = 0.6) -> np.ndarray:
    """Slope 1 turning smoothly to 0.3 around v0: p = V - 0.7 w softplus((V - v0) / w), whose two
    asymptotes (p = V and p = 0.3 V + 0.7 v0) meet at V = v0."""
    return dv - 0.7 * width * np.logaddexp(0.0, (dv - v0) / width)


@pytest.mark.parametrize("steps", [(0.5, 0.25), (0.4, 0.1)])
def test_pcr_rule_knee_does_not_move_with_the_step_size(steps):
    """The same smooth knee sampled at two step sizes (starting at different places): the knee
    volume is near the asymptotes' meeting point and the two readings agree within 0.5 %. (Reading
    the state of the largest slope drop itself gave readings 2.1 % apart for the first pair.)"""
    readings = []
    for h in steps:
        dv = np.concatenate([[0.0], np.arange(0.3 * h, 12.0, h)])
        readings.append(read_pcr(dv, _smooth_knee(dv)))
    assert all(r.rule == "knee" for r in readings)
    for r in readings:
        assert r.dv_mm3 == pytest.approx(5.0, rel=0.01)
    assert readings[0].p_mpa == pytest.approx(readings[1].p_mpa, rel=5e-3)


def test_pcr_rule_a_mild_softening_is_no_buckling():
    dv = np.linspace(0.0, 5.0, 11)
    p = dv - 0.03 * dv**2  # the slope falls to 70 % only at the end: no knee
    assert read_pcr(dv, p).p_mpa is None


def test_pcr_rule_no_buckling_on_a_straight_path():
    dv = np.linspace(0.0, 1.0, 11)
    r = read_pcr(dv, 3.0 * dv)
    assert r.p_mpa is None and "before buckling" in r.why


def test_pcr_rule_snap_back_at_the_peak_reads_the_highest_point():
    """The volume turns back at the peak (pseudo-arc-length follows it) and the pressure falls
    only after the turn: pcr is the highest point, by the snap-back rule."""
    dv = np.array([0.0, 1.0, 2.0, 3.0, 3.05, 3.02, 2.9, 2.8])
    p = np.array([0.0, 1.0, 2.0, 3.0, 3.04, 3.0, 2.9, 2.85])
    r = read_pcr(dv, p)
    assert r.rule == "snap-back" and r.p_mpa == pytest.approx(3.04) and r.dv_mm3 == pytest.approx(3.05)


def test_pcr_rule_snap_back_before_the_pressure_has_dropped():
    """The walled L36 sample's shape (docs/inflate.md): the volume turns back at the highest
    pressure, which then falls by less than DROP in the states computed: the experiment jumps at
    the largest volume, so pcr is the pressure there, by the snap-back rule."""
    dv = np.array([0.0, 18.17, 20.83, 22.60, 22.835, 22.825, 22.815, 22.809])
    p = np.array([0.0, 0.708, 0.803, 0.8525, 0.8562, 0.8554, 0.8550, 0.8549])
    r = read_pcr(dv, p)
    assert r.rule == "snap-back" and r.p_mpa == pytest.approx(0.8562) and r.dv_mm3 == pytest.approx(22.835)
    # a fall below the peak after the turn (on branches the experiment jumps over) changes nothing
    r = read_pcr(np.append(dv, 22.5), np.append(p, 0.84))
    assert r.rule == "snap-back" and r.p_mpa == pytest.approx(0.8562)


def test_pcr_rule_a_snap_back_after_a_maximum_is_read_as_the_maximum():
    """The pressure peaks and falls DROP below it before the volume turns back: the maximum
    comes first along the path (the snap-back rule would read a lower pressure)."""
    dv = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 4.9])
    p = np.array([0.0, 1.0, 2.0, 2.2, 2.1, 2.05, 2.0])
    r = read_pcr(dv, p)
    assert r.rule == "maximum" and 2.2 <= r.p_mpa < 2.25


def test_pcr_rule_a_peak_that_falls_only_after_the_turn_is_no_maximum():
    """The gripper's thin-row plateau (docs/inflate.md): a small peak (0.9017 kPa), a fall of
    0.07 %, a higher volume maximum (0.9091 kPa) where the volume turns back, then the pressure falls
    1.4 % on the unstable branches. Only the states before the turn can make a maximum: pcr is the
    pressure at the largest volume, where the experiment jumps."""
    dv = np.array([0.0, 8.06, 9.12, 9.27, 9.33, 9.35, 9.69, 10.02, 10.087, 10.07, 9.9, 9.55])
    p = np.array(
        [0.0, 0.863, 0.8974, 0.90167, 0.90127, 0.90100, 0.9038, 0.9087, 0.9091, 0.9087, 0.905, 0.889]
    )
    r = read_pcr(dv, p)
    assert r.rule == "snap-back" and r.p_mpa == pytest.approx(0.9091) and r.dv_mm3 == pytest.approx(10.087)


def test_pcr_rule_ignores_a_wobble_below_the_drop_tolerance():
    dv = np.linspace(0.0, 2.0, 21)
    p = np.minimum(dv, 1.0) + np.where(np.isclose(dv, 1.1), -0.001, 0.0)  # a 0.1 % dip on a plateau
    r = read_pcr(dv, p)
    assert r.rule == "knee"


def test_step_units_follow_the_next_buckling_to_come():
    """The fluidic switch's cells (analytical pcr 0.63 and 3.17 kPa): steps sized to the thin
    cell's buckling until the pressure is 1.25 x past it, then to the thick cell's; one wall, one
    unit all along."""
    unit = step_units([3.17e-3, 0.63e-3], 2.0e4)  # compliance in mm^3/MPa
    assert unit(0.0) == unit(0.78e-3) == pytest.approx(2.0e4 * 0.63e-3)
    assert unit(0.8e-3) == unit(3.9e-3) == pytest.approx(2.0e4 * 3.17e-3)
    assert unit(10e-3) == pytest.approx(2.0e4 * 3.17e-3)  # all past: the highest
    one = step_units([1.0e-3], 5.0)
    assert one(0.0) == one(5e-3) == pytest.approx(5.0e-3)


# ---- the FE problem ----------------------------------------------------------------------------


def test_reference_cavity_volume_is_the_closed_form(tiny_cell):
    design, _, space = tiny_cell
    problem = build_problem(space)
    # the periodic cell: 2 x 2 cells of the design's first cell (closed form of a 2 x 2 design)
    closed = cavity_volume_mm3(design.replace(rows=2, cols=2, h=design.h[0][0]))
    assert closed == pytest.approx(4 * design.L * (design.d**2 - math.pi * (design.R + 0.75) ** 2))
    assert problem.v0_mm3 == pytest.approx(closed, rel=1e-4)


def test_the_inflated_cavity_volume_is_the_deformed_meshs(templates):
    """The volume the path prescribes (``problem.volume``: only the z part of the deformed area
    vector, Cof F N) against the cavity of the deformed mesh itself: a walled 1 x 1 cell (a closed
    cavity), inflated by 5 % and 15 % of its volume (up to 2 mm of displacement), the mesh
    moved by the solution, the volume from the divergence theorem with x, y and z each on their
    own. The three agree with it to 1e-8, and the x and y ones are not the formula's own."""
    design = load_design(templates / "paper_L36.yaml").replace(rows=1, cols=1, L=12, h=1.5)
    body = mesh_body(design, "coarse", periodic=False)
    space = solid_space(body, design.material.E_mpa, design.material.nu, periodic=False)
    problem = build_problem(space)
    problem.p_scale_mpa = 0.01
    problem.compliance_mm3_per_mpa = linear_compliance(problem)
    mesh, n = body.mesh, -ngs.specialcf.normal(3)  # the cavity's outward normal
    cavity = mesh.Boundaries(CAVITY)

    def mesh_volumes() -> list[float]:
        return [
            ngs.Integrate(c * n[i] * ngs.ds(definedon=cavity), mesh)
            for i, c in enumerate((ngs.x, ngs.y, ngs.z))
        ]

    assert mesh_volumes() == pytest.approx([problem.v0_mm3] * 3, rel=1e-10)
    for fraction in (0.05, 0.15):
        ok, _, _ = newton(problem, fraction * problem.v0_mm3)
        assert ok
        target = (1 + fraction) * problem.v0_mm3
        assert problem.volume() == pytest.approx(target, rel=VOL_TOL)
        mesh.SetDeformation(problem.state.components[0])
        try:
            volumes = mesh_volumes()
        finally:
            mesh.UnsetDeformation()
        assert volumes == pytest.approx([problem.volume()] * 3, rel=1e-8)
    assert np.abs(problem.state.components[0].vec.FV().NumPy()).max() > 1.0  # mm: not a small strain


def test_small_inflation_follows_the_linear_solid(tiny_cell):
    """dp/dV of the first small step equals 1 / compliance of the LINEAR solid model (its own forms,
    :func:`sponge_fab.solve.solid.stiffness`), and the nonlinear problem's own linearisation."""
    design, body, space = tiny_cell
    # linear solid: K0 u0 = f (unit cavity pressure), compliance = int u0 . n_cavity over the cavity
    with ngs.TaskManager():
        a = stiffness(space)
        inv = a.mat.Inverse(space.free, inverse="sparsecholesky")
        f = unit_pressure_load(space)
    gf = ngs.GridFunction(space.fes)
    condensed_solve(a, inv, f, gf.vec)
    c_linear = ngs.InnerProduct(f, gf.vec)

    problem = build_problem(space)
    c_nonlinear = linear_compliance(problem)
    assert c_nonlinear == pytest.approx(c_linear, rel=1e-8)
    dv = 1e-4 * problem.v0_mm3
    ok, iters, _ = newton(problem, dv)
    assert ok and iters <= 4
    assert abs(problem.volume() - problem.v0_mm3 - dv) <= VOL_TOL * problem.v0_mm3
    assert problem.p_mpa / dv == pytest.approx(1.0 / c_linear, rel=2e-3)


def test_the_jumps_constrained_solve_meets_the_closed_form_stiffness(tiny_cell):
    """The jump's solve at fixed volume with a prescribed amplitude s along a direction phi
    (inflate._constrained_newton): at a small inflation the energy is quadratic, so its slope is
    lam = s / (phi . S phi), S the compliance at fixed volume, S = K^-1 - (K^-1 b)(K^-1 b)^T / (b .
    K^-1 b), from the tangent's own solves; the volume and the amplitude are met."""
    from sponge_fab.solve.inflate import _constrained_newton, _Factorisation

    design, body, space = tiny_cell
    problem = build_problem(space)
    linear_compliance(problem)
    dv = 1e-5 * problem.v0_mm3
    assert newton(problem, dv)[0]
    ref = problem.state.vec.CreateVector()
    ref.data = problem.state.vec
    # phi: an ovalising field of the cell's walls (x x - y y, smooth, not a volume change)
    shape = ngs.GridFunction(space.fes)
    shape.components[0].Set(ngs.CF((ngs.x - 15.0, -(ngs.y - 15.0), 0)))
    phi = problem.state.vec.CreateVector()
    phi.FV().NumPy()[:] = shape.vec.FV().NumPy() * problem.u_dofs
    phi.data *= 1.0 / np.linalg.norm(phi.FV().NumPy())
    fact = _Factorisation(problem)
    fact.refresh()
    b, y2, y3 = (problem.state.vec.CreateVector() for _ in range(3))
    problem.volume_form.Apply(problem.state.vec, b)
    b.FV().NumPy()[~problem.mask] = 0.0
    fact.solve(b, y2)
    fact.solve(phi, y3)
    bn, y2n, y3n, phin = (v.FV().NumPy() * problem.mask for v in (b, y2, y3, phi))
    s_phi = y3n - y2n * (bn @ y3n) / (bn @ y2n)
    kappa = 1.0 / float(phin @ s_phi)
    s = 1e-4
    problem.state.vec.data += s * phi
    ok, lam = _constrained_newton(problem, dv, phi, phi, ref, s, 0.0)
    assert ok
    assert lam == pytest.approx(kappa * s, rel=1e-3)
    assert abs(problem.volume() - problem.v0_mm3 - dv) <= VOL_TOL * problem.v0_mm3
    assert float(phin @ (problem.state.vec.FV().NumPy() - ref.FV().NumPy())) == pytest.approx(s, rel=1e-9)
    # the load along phi, the amplitude along another direction (a later step's secant): the
    # state moves by lam S phi, so lam = s / (normal . S phi)
    twist = ngs.GridFunction(space.fes)
    twist.components[0].Set(ngs.CF((-(ngs.y - 15.0), ngs.x - 15.0, 0.1 * ngs.z)))
    normal = problem.state.vec.CreateVector()
    normal.FV().NumPy()[:] = twist.vec.FV().NumPy() * problem.u_dofs
    normal.FV().NumPy()[:] = phin + normal.FV().NumPy() / np.linalg.norm(normal.FV().NumPy())
    normal.data *= 1.0 / np.linalg.norm(normal.FV().NumPy())
    normaln = normal.FV().NumPy() * problem.mask
    problem.state.vec.data = ref
    problem.pressure.Set(0.0)
    assert newton(problem, dv)[0]
    problem.state.vec.data += s * normal
    ok, lam = _constrained_newton(problem, dv, phi, normal, ref, s, 0.0)
    assert ok
    assert lam == pytest.approx(s / float(normaln @ s_phi), rel=1e-3)
    assert float(normaln @ (problem.state.vec.FV().NumPy() - ref.FV().NumPy())) == pytest.approx(s, rel=1e-9)


@pytest.mark.slow  # an eigen-solve or an inflation path on a solid mesh: 13-29 s
def test_tangent_modes_are_eigenpairs_of_the_tangent_and_interlace_at_fixed_volume(tiny_cell):
    """tangent_modes (the jump's test of where it lands): at the unloaded state every eigenvalue
    nearest zero is positive, each returned pair is an eigenpair of the assembled condensed
    tangent on the displacement dofs (free, or projected on dV/du . du = 0 for fixed volume, the
    mode then keeping the volume), and fixing the volume, a rank-one restriction, interlaces:
    free_i <= fixed_i <= free_i+1 (Cauchy)."""
    import scipy.sparse as sp

    from sponge_fab.solve.inflate import tangent_modes

    design, body, space = tiny_cell
    problem = build_problem(space)
    linear_compliance(problem)
    free_vals, free_modes = tangent_modes(problem, 4, fixed_volume=False, tol=1e-9)
    vol_vals, vol_modes = tangent_modes(problem, 4, fixed_volume=True, refactorise=False, tol=1e-9)
    assert all(v > 0 for v in free_vals) and free_vals == sorted(free_vals)
    data, indices, indptr = problem.energy.mat.CSR()  # assembled by tangent_modes, at u = 0
    n = problem.energy.mat.height
    ud = problem.u_dofs
    K = sp.csr_matrix((data, indices, indptr), shape=(n, n))[ud][:, ud]
    b = problem.state.vec.CreateVector()
    problem.volume_form.Apply(problem.state.vec, b)
    bn = b.FV().NumPy()[ud] / np.linalg.norm(b.FV().NumPy()[ud])
    for lam, mode in zip(free_vals, free_modes, strict=True):
        m = mode[ud]
        assert np.linalg.norm(K @ m - lam * m) <= 5e-3 * lam  # Lanczos to 1e-9 (at 1e-5 up to 7e-3, measured)
    for lam, mode in zip(vol_vals, vol_modes, strict=True):
        m = mode[ud]
        km = K @ m
        assert abs(float(bn @ m)) <= 1e-8
        assert np.linalg.norm(km - bn * float(bn @ km) - lam * m) <= 5e-3 * lam
    for i in range(3):
        assert free_vals[i] * (1 - 1e-6) <= vol_vals[i] <= free_vals[i + 1] * (1 + 1e-6)


# ---- pore widths and contact onsets -------------------------------------------------------------


@pytest.mark.slow  # an eigen-solve or an inflation path on a solid mesh: 13-29 s
def test_imperfection_mode_is_normalised_and_signed(tiny_cell):
    """Mode 1 for the imperfection (the FE stage's engine): max |u| = 1 at the vertices, the
    largest vertex component positive (the sign does not depend on the eigen-solver), and its
    pressure that of the solid's other solver on the same mesh."""
    from sponge_fab.analytical import predict
    from sponge_fab.solve.inflate import mode1_imperfection, vertex_dofs

    design, body, space = tiny_cell
    p_an = min(c.buckling.pcr_mpa for c in predict(design))
    field_, pcr, shift = mode1_imperfection(space, p_an)
    vert = field_.vec.FV().NumPy()[vertex_dofs(field_.space, body.mesh.nv)]
    assert np.linalg.norm(vert, axis=1).max() == pytest.approx(1.0, abs=1e-9)
    flat = vert.ravel()
    assert flat[np.argmax(np.abs(flat))] > 0
    assert 0 < shift < pcr  # the proved shift lies below mode 1
    # the same pressure as the solid's other solver (NGSolve's factorisation and its own Lanczos,
    # unshifted), which the imperfection used before
    from sponge_fab.solve.solid import solve_solid_buckling

    assert solve_solid_buckling(space, 2, True).pcr_mpa[0] == pytest.approx(pcr, rel=1e-6)
    # the seed's lobes, read as the states' are (inflate.cells_of): one reading per cell of the
    # periodic cell (the lobe counts themselves: the made-up lobes of the pattern test below)
    from sponge_fab.solve.inflate import cells_of

    seed = cells_of(body, design.d, vert)
    assert sorted((c.row, c.col) for c in seed) == [(0, 0), (0, 1), (1, 0), (1, 1)]


def test_the_quadratic_predictor_is_exact_on_a_parabola_and_on_a_line():
    from sponge_fab.solve.inflate import _extrapolation

    def f(x: float) -> float:
        return 2.0 + 3.0 * x - 0.5 * x * x

    for a, b, t in ((1.0, 1.0, 1.0), (0.4, 1.3, 0.9), (2.0, 0.5, 3.0)):
        w = _extrapolation([a, b], t)
        assert sum(w) == pytest.approx(1.0)
        assert w[0] * f(0.0) + w[1] * f(-a) + w[2] * f(-a - b) == pytest.approx(f(t))
        assert w[0] * 0.0 + w[1] * -a + w[2] * (-a - b) == pytest.approx(t)  # a line stays one
        assert _extrapolation([a], t) == pytest.approx([1 + t / a, -t / a])  # one gap: the secant
    assert _extrapolation([], 0.7) == [1.0]  # the first step starts from the reference


def test_seed_modes_are_mode1_and_the_lowest_of_each_other_lobe_count_in_the_window():
    from sponge_fab.solve.inflate import seed_modes

    # shaped like the L36 cell's spectrum (coarse, clear length): three-lobe modes, the two-lobe
    # 2.9 % up (the real one has eight three-lobe modes first)
    pcrs = [0.9177, 0.9190, 0.9210, 0.9229, 0.9447, 0.9460, 1.10]
    lobes = [3, 3, 3, 3, 2, 2, 4]
    assert seed_modes(pcrs, lobes, 0.05) == [0, 4]  # not the second two-lobe, not beyond 5 %
    assert seed_modes(pcrs, lobes, 0.02) == [0]  # the two-lobe lies outside
    assert seed_modes(pcrs, lobes, 0.0) == [0]
    assert seed_modes(pcrs, lobes, 0.5) == [0, 4, 6]
    assert seed_modes([1.0], [2], 0.05) == [0]


def test_a_modes_lobe_count_is_the_n_with_the_largest_share():
    from sponge_fab.solve.modes import CellMode, lobes_of

    def cell(k: int, n: int, amplitude: float, share: float) -> CellMode:
        return CellMode(k // 2, k % 2, n, amplitude, share, 0.0, (), (0.0, 0.0))

    # two cells of three lobes carry 0.7 of the mode, two of two lobes 0.3: three lobes
    mixed = [cell(0, 3, 1.0, 0.4), cell(1, 2, 0.8, 0.2), cell(2, 3, 0.9, 0.3), cell(3, 2, 0.5, 0.1)]
    assert lobes_of(mixed) == 3
    # a three-lobe cell that barely moves (below PARTICIPATION of the largest) does not count
    assert lobes_of([cell(0, 2, 1.0, 0.55), cell(1, 3, 0.1, 0.45)]) == 2


@pytest.mark.slow  # an eigen-solve or an inflation path on a solid mesh: 13-29 s
def test_seed_imperfection_sums_one_mode_of_each_lobe_count(short_cell):
    """The seed's field: window 0 is mode 1 itself; a wide window sums the chosen modes (one per
    lobe count, mode 1 first, pressures ascending) and scales the sum to max |u| = 1. (The short
    cell: its eight lowest modes have six and seven lobes; the tiny cell's mid-height band, where
    lobes are read, has no vertices.)"""
    from sponge_fab.analytical import predict
    from sponge_fab.solve.inflate import buckling_modes, mode1_imperfection, seed_imperfection, vertex_dofs

    design, body, space = short_cell
    p_an = min(c.buckling.pcr_mpa for c in predict(design))
    nv = body.mesh.nv
    mode1, pcr1, _ = mode1_imperfection(space, p_an)
    vdofs = vertex_dofs(mode1.space, nv)
    alone, info = seed_imperfection(space, p_an, design.d, 0.0)
    assert [m["mode"] for m in info["modes"]] == [1] and len(info["spectrum"]) == 1
    assert np.allclose(alone.vec.FV().NumPy(), mode1.vec.FV().NumPy(), atol=1e-9)
    wide, info = seed_imperfection(space, p_an, design.d, 10.0)
    chosen = [m["mode"] for m in info["modes"]]
    spectrum = info["spectrum"]
    assert chosen[0] == 1 and info["modes"][0]["pcr_kpa"] == pytest.approx(1000 * pcr1, rel=1e-6)
    assert [q["pcr_kpa"] for q in spectrum] == sorted(q["pcr_kpa"] for q in spectrum)
    ns = [m["n"] for m in info["modes"]]
    assert len(set(ns)) == len(ns) == len({q["n"] for q in spectrum}) >= 2  # one mode per n
    for m in info["modes"]:  # each the lowest of its n
        assert m["pcr_kpa"] == min(q["pcr_kpa"] for q in spectrum if q["n"] == m["n"])
    vecs, _, _ = buckling_modes(space, p_an, len(spectrum))
    total = sum(vecs[k - 1][space.vertex_dofs] for k in chosen)
    vert = wide.vec.FV().NumPy()[vdofs]
    assert np.linalg.norm(vert, axis=1).max() == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(vert, total / np.linalg.norm(total, axis=1).max(), atol=1e-6)


def _ring(n: int, a: float, b: float, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + a * np.cos(t), cy + b * np.sin(t)])


def test_pore_section_of_a_circle_an_ellipse_and_an_offset_circle():
    n = 720
    circle = pores.section(_ring(n, 4.0, 4.0), 0.0, 0.0)
    assert circle.min_width_mm == pytest.approx(8.0, rel=1e-4)
    assert circle.max_width_mm == pytest.approx(8.0, rel=1e-4)
    assert circle.inscribed_mm == pytest.approx(8.0, rel=1e-4)
    ellipse = pores.section(_ring(n, 5.0, 3.0), 0.0, 0.0)  # a two-lobe pore: a slot
    assert ellipse.min_width_mm == pytest.approx(6.0, rel=1e-4)
    assert ellipse.max_width_mm == pytest.approx(10.0, rel=1e-4)
    assert ellipse.inscribed_mm == pytest.approx(6.0, rel=1e-4)
    moved = pores.section(_ring(n, 4.0, 4.0, cx=1.0), 0.0, 0.0)  # the pore slid off the axis by 1 mm
    assert moved.min_width_mm == pytest.approx(8.0, rel=1e-4)
    assert moved.inscribed_mm == pytest.approx(6.0, rel=1e-4)  # the object on the axis is touched first


def test_pore_order_by_angle_closes_the_polygon():
    ring = _ring(40, 4.0, 4.0, cx=10.0, cy=-2.0)
    shuffled = ring[np.random.default_rng(0).permutation(40)]
    ordered = shuffled[pores.ring_order(shuffled, 10.0, -2.0)]
    assert pores.section(ordered, 10.0, -2.0).min_width_mm == pytest.approx(
        8.0 * np.cos(np.pi / 40), rel=1e-3
    )


def test_contact_onset_is_interpolated_between_the_bracketing_states():
    p = np.array([0.0, 1.0, 2.0, 3.0])
    w = np.array([9.0, 8.5, 7.0, 5.0])
    assert pores.contact_onset(p, w, 8.0) == pytest.approx(1.0 + 0.5 / 1.5)
    assert pores.contact_onset(p, w, 4.0) is None  # never reached on the path
    assert pores.contact_onset(p, w, 9.5) == 0.0  # touched at rest


def test_pore_widths_read_from_the_mesh_follow_a_prescribed_ovalisation(tiny_cell):
    """The pore faces' mid-height vertices of the real (periodic) mesh, moved by an exact
    ovalisation u = eps (x', -y') about each pore's axis: widths (1 -/+ eps) 2(R - h/2)."""
    design, body, _ = tiny_cell
    rest = body.rest_points()
    eps = 0.1
    u = np.zeros_like(rest)
    for _, _, cx, cy, mask in cylinder_vertices(body, design.d, face="pore"):
        u[mask, 0] = eps * (rest[mask, 0] - cx)
        u[mask, 1] = -eps * (rest[mask, 1] - cy)
    result = InflationResult(design.name, "periodic 2x2 cell", "coarse", 0, 1.0, 1.0, {})
    result.points = [PathPoint(0.0, 0.0, 0, 0, 0.0), PathPoint(1.0, 0.001, 1, 1, 1.0)]
    result.states = [np.zeros_like(rest), u]
    with_object = design.replace(actuation={"object_diameter": 17.0})
    read_pores(result, body, with_object, np.zeros_like(rest))
    bore = 2 * design.R - design.h[0][0]
    assert sorted(result.pores) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    for sections in result.pores.values():
        at_rest, oval = sections
        # the rest section is the circle; the ovalisation is read through the mesh's straight edges
        assert at_rest.min_width_mm == pytest.approx(bore, rel=1e-9)
        assert at_rest.max_width_mm == pytest.approx(bore, rel=1e-9)
        assert oval.min_width_mm == pytest.approx((1 - eps) * bore, rel=3e-3)
        assert oval.max_width_mm == pytest.approx((1 + eps) * bore, rel=3e-3)
        assert oval.inscribed_mm == pytest.approx((1 - eps) * bore, rel=3e-3)
    size, onset = result.objects[(0, 0)]  # 17 mm: reached between rest (18.5) and the oval (16.65)
    at_rest, oval = result.pores[(0, 0)]
    expected = (at_rest.inscribed_mm - 17.0) / (at_rest.inscribed_mm - oval.inscribed_mm)
    assert size == 17.0 and onset == pytest.approx(expected)


def _lobes(body, design, n: int, eps: float, flip: bool) -> np.ndarray:
    """Vertex displacements moving every cylinder radially by ``eps r cos(n theta)`` about its
    axis (``flip``: with the sign alternating between neighbouring cells, as in alternating
    ellipses for n = 2)."""
    rest = body.rest_points()
    u = np.zeros_like(rest)
    for i, j, cx, cy, mask in cylinder_vertices(body, design.d):
        dx, dy = rest[mask, 0] - cx, rest[mask, 1] - cy
        sign = -1.0 if flip and (i + j) % 2 else 1.0
        w = sign * eps * np.cos(n * np.arctan2(dy, dx))
        u[mask, 0], u[mask, 1] = w * dx, w * dy
    return u


def test_pattern_of_a_path_that_ends_early_is_read_on_the_volume_controlled_path(templates):
    """A path that ends before 1.2 x dV(pcr) inside a snap-back: the pattern is read at the last
    state the experiment reaches (alternating ellipses there), not at the path's last state,
    which lies on an unstable branch (three lobes there), and the note says which state. (The
    short cell: the tiny one has no vertices in the mid-height band the lobes are read in.)"""
    design = load_design(templates / "paper_L36.yaml").replace(L=12.0)
    body = mesh_body(design, "coarse", periodic=True)
    ellipses = _lobes(body, design, 2, 0.05, flip=True)
    lobes3 = _lobes(body, design, 3, 0.05, flip=False)
    zero = np.zeros_like(ellipses)
    from sponge_fab.solve.inflate import cells_of  # what reads the seed's lobes too

    assert [c.n for c in cells_of(body, design.d, lobes3)] == [3, 3, 3, 3]
    assert [c.n for c in cells_of(body, design.d, ellipses)] == [2, 2, 2, 2]

    def run(dv, p):
        result = InflationResult(design.name, "periodic 2x2 cell", "coarse", 0, 1.0, 1.0, {})
        result.points = _path(dv, p)
        result.states = [zero, 0.5 * ellipses, ellipses, lobes3, lobes3]
        result.pcr = read_pcr(np.array(dv), np.array([pt.p_mpa for pt in result.points]))
        read_pattern(result, body, design.d)
        return result

    # the volume turns back after state 2 (a snap-back read at dV = 2): states 3 and 4 are unstable
    inside = run([0.0, 1.0, 2.0, 1.9, 1.7], [0.0, 1.0, 2.0, 1.9, 1.8])
    assert inside.pcr.rule == "snap-back" and inside.pcr.dv_mm3 == 2.0
    assert inside.pattern_at is inside.points[2]
    assert inside.pattern == "alternating-ellipses" and {c.n for c in inside.cells} == {2}
    assert inside.notes == [
        "pattern read at the last state of the volume-controlled path (state 2, dV = 2.0 mm^3; "
        "the 2 states after it lie on branches the experiment jumps over): the path ends before "
        "1.2 x the volume change at pcr"
    ]
    # the same states at growing volumes (a pressure maximum): the last state is on the path
    rising = run([0.0, 1.0, 2.0, 2.05, 2.1], [0.0, 1.0, 2.0, 1.99, 1.9])
    assert rising.pcr.rule == "maximum" and rising.pattern_at is rising.points[4]
    assert rising.pattern == "three-lobe"
    assert rising.notes == [
        "pattern read at the last state of the volume-controlled path (dV = 2.1 mm^3): the path "
        "ends before 1.2 x the volume change at pcr"
    ]


def test_object_diameter_must_fit_the_pore(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = (Path(__file__).resolve().parents[1] / "templates" / "paper_L36.yaml").read_text()
    bad.write_text(text + "actuation: {object_diameter: 18.5}\n")
    res = CliRunner().invoke(app, ["predict", str(bad)])
    assert res.exit_code == 2
    assert "actuation.object_diameter[0][0] = 18.5 mm: the object must fit the pore at rest" in res.output
    assert len(res.output.strip().splitlines()) == 1


# ---- the command -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--to-volume", "1", "--to-pressure", "1"], "not both"),
        (["--to-volume", "-2"], "--to-volume -2.0: must be a positive number"),
        (["--to-pressure", "0"], "--to-pressure 0.0: must be a positive number"),
        (["--fidelity", "ultra"], "must be one of coarse, default, fine"),
        (["--imperfection", "1.5"], "--imperfection 1.5"),
        (["--seed-window", "-0.1"], "--seed-window -0.1: must be a fraction of mode 1's pcr in [0, 1)"),
        (["--seed-window", "1"], "--seed-window 1.0: must be a fraction"),
    ],
)
def test_inflate_refuses_bad_options(tmp_path, templates, args, words):
    out = tmp_path / "inflate"
    res = CliRunner().invoke(app, ["inflate", str(templates / "paper_L36.yaml"), "-o", str(out), *args])
    assert res.exit_code == 2, res.output
    assert words in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert not out.exists()


def test_inflate_refuses_a_bad_design(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrows: 0\n")
    out = tmp_path / "inflate"
    res = CliRunner().invoke(app, ["inflate", str(bad), "-o", str(out)])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert not out.exists()


# ---- the volume-controlled path (snap-backs) ---------------------------------------------------


def _path(dv, p):
    return [PathPoint(v, q, 1, 1, 1.0) for v, q in zip(dv, p, strict=True)]


def test_volume_controlled_path_jumps_over_a_snap_back():
    """The equilibrium path turns back in volume after dV = 3 and passes it again between the
    states 6 and 7: the states 4-6 are skipped by the experiment, which jumps at dV = 3 to the
    path's pressure there (linear between states 6 and 7)."""
    dv = [0.0, 1.0, 2.0, 3.0, 2.5, 2.0, 2.6, 3.2, 4.0]
    p = [0.0, 1.0, 2.0, 3.0, 2.9, 2.5, 2.2, 2.4, 2.8]
    points = _path(dv, p)
    assert volume_controlled(points).tolist() == [True] * 4 + [False] * 3 + [True] * 2
    (sn,) = snaps(points)
    assert (sn.start, sn.end, sn.dv_mm3, sn.p_from_mpa) == (3, 7, 3.0, 3.0)
    assert sn.p_to_mpa == pytest.approx(2.2 + (3.0 - 2.6) / 0.6 * 0.2)


def test_a_computed_jump_lands_on_the_experiments_path_at_the_turns_volume():
    """A jump at fixed volume (jump_at_fixed_volume) appends the state it landed on, at the turn's
    volume (here a hair below it, as Newton meets the volume): that state is on the
    volume-controlled path, and the snap's pressure after the jump is its own, not an
    interpolation; the states after it follow the ordinary rule."""
    points = _path([0.0, 1.0, 2.0, 3.0, 2.9], [0.0, 1.0, 2.0, 3.0, 2.95])
    points.append(PathPoint(3.0 - 1e-9, 1.7, 0, 0, 0.0, jumped=True))
    points += _path([3.5, 3.4, 4.0], [1.9, 1.8, 2.1])
    assert volume_controlled(points).tolist() == [True] * 4 + [False, True, True, False, True]
    first, second = snaps(points)
    assert first.computed and (first.start, first.end, first.dv_mm3) == (3, 5, 3.0)
    assert (first.p_from_mpa, first.p_to_mpa, first.skipped) == (3.0, 1.7, 1)
    assert not second.computed and second.p_to_mpa == pytest.approx(1.8 + (3.5 - 3.4) / 0.6 * 0.3)
    result = InflationResult("x", "periodic 2x2 cell", "coarse", 1, 1.0, 1.0, {}, points=points)
    read_snaps(result)
    assert "the jump at fixed volume was computed" in result.notes[0] and "1700.0000 kPa" in result.notes[0]
    assert "returns to that volume" in result.notes[1]


def test_a_path_that_ends_inside_a_snap_back_has_no_jump_and_says_so():
    points = _path([0.0, 1.0, 2.0, 1.5, 1.8], [0.0, 1.0, 1.5, 1.4, 1.3])
    assert volume_controlled(points).tolist() == [True, True, True, False, False]
    assert snaps(points) == []
    result = InflationResult("x", "periodic 2x2 cell", "coarse", 1, 1.0, 1.0, {}, points=points)
    read_snaps(result)
    assert result.snaps == [] and "did not return to it" in result.notes[-1]


def test_the_json_and_the_curve_carry_the_jump(tmp_path):
    from sponge_fab.solve.inflate_output import plot_pv, result_dict

    dv = [0.0, 1000.0, 2000.0, 3000.0, 2500.0, 2000.0, 2600.0, 3200.0, 4000.0]
    p = [0.0, 0.2, 0.4, 0.6, 0.58, 0.5, 0.44, 0.48, 0.56]
    points = [PathPoint(v, q / 1000, 1, 1, 1.0) for v, q in zip(dv, p, strict=True)]
    result = InflationResult("x", "periodic 2x2 cell", "coarse", 1, 50000.0, 1.0, {}, points=points)
    read_snaps(result)
    record = result_dict(result, 0.9)
    assert [s["volume_controlled"] for s in record["steps"]] == [True] * 4 + [False] * 3 + [True] * 2
    (jump,) = record["snaps"]
    assert jump["dv_ml"] == 3.0 and jump["p_from_kpa"] == pytest.approx(0.6)
    assert (
        jump["p_to_kpa"] == pytest.approx(0.44 + (3000 - 2600) / 600 * 0.04) and jump["unstable_steps"] == 3
    )
    assert any(n.startswith("snap-back at dV = 3000.0 mm^3") for n in record["notes"])
    plot_pv(result, 0.9, tmp_path / "pv.png")
    assert (tmp_path / "pv.png").stat().st_size > 0


def test_an_interrupt_inside_a_jump_closes_its_log_and_says_where():
    """inflate's handler of Ctrl-C / SIGTERM (with ``interruptible``): the path's end, the signal
    and a jump that was under way, marked failed (a finished jump keeps its own record)."""
    from sponge_fab.solve.inflate import _interrupted

    result = InflationResult("x", "periodic 2x2 cell", "coarse", 1, 1.0, 1.0, {})
    result.points = _path([0.0, 1500.0, 2500.0], [0.0, 0.001, 0.0015])
    result.jumps = [{"dv_mm3": 1.0, "p_to_kpa": 1.0}, {"dv_mm3": 2500.0, "stages": [{}]}]
    _interrupted(result, signal.SIGTERM)
    assert result.interrupted == 15
    assert (
        result.stopped
        == "interrupted (SIGTERM) after 2 steps, at dV = 2500.0 mm^3 (2.5000 ml), p = 1.5000 kPa"
    )
    assert "failed" not in result.jumps[0]
    assert result.jumps[1]["failed"] == "interrupted (SIGTERM) during the jump"


@pytest.mark.slow  # an eigen-solve or an inflation path on a solid mesh: 13-29 s
def test_ctrl_c_ends_the_path_and_keeps_what_it_computed(tmp_path, templates):
    """A real SIGINT to ``sponge-fab inflate`` once it has written two states (the short periodic
    cell, no imperfection, so no buckling solve): exit 130, one line that says where and what was
    kept, no traceback; the JSON, inflate.json, pv.csv, pv.png and the series all hold the same
    converged states."""
    design = tmp_path / "short.yaml"
    design.write_text((templates / "paper_L36.yaml").read_text().replace("L: 36 ", "L: 12 "))
    out = tmp_path / "inflate"
    root = Path(__file__).resolve().parents[1]
    args = ["inflate", str(design), "-o", str(out), "--periodic", "--json", "--imperfection", "0"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "sponge_fab", *args, "--to-volume", "1000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=root,
        env={**os.environ, "PYTHONPATH": str(root)},
    )
    deadline = time.monotonic() + 600

    def states() -> int:  # the run writes into a new folder beside OUT, swapped in at the end
        return max((len(p.read_text().splitlines()) - 1 for p in tmp_path.glob(".sfab-*/pv.csv")), default=0)

    while states() < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no three states in 10 min"
        time.sleep(0.2)
    assert not out.exists()  # OUT appears whole, once the path has ended
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("inflate: interrupted (Ctrl-C) after ") and last.endswith(f"up to there in {out}")
    assert "\ninterrupted\n" not in stderr  # the command reported it; no second word from the entry point
    data = json.loads(stdout[stdout.index("{") :])
    assert data["stopped"].startswith("interrupted (Ctrl-C) after ")
    assert json.loads((out / "inflate.json").read_text())["stopped"] == data["stopped"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".sfab-")] == []
    rows = list(csv.DictReader((out / "pv.csv").open()))
    assert len(rows) == len(data["steps"]) >= 3
    assert [float(r["p_kpa"]) for r in rows] == pytest.approx([st["p_kpa"] for st in data["steps"]])
    assert (out / "pv_states.pvd").read_text().count("<DataSet") == len(rows)
    assert len(list((out / "pv_states").glob("*.vtu"))) == len(rows)
    assert (out / "pv.png").stat().st_size > 0
    assert f"after {len(rows) - 1} steps" in data["stopped"]


def test_a_path_without_snap_back_is_all_volume_controlled():
    points = _path([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.9, 1.1])  # a pressure maximum, no snap-back
    assert volume_controlled(points).all() and snaps(points) == []


# ---- path runs (slow) --------------------------------------------------------------------------


@pytest.mark.slow
def test_inflate_command_writes_the_path(tmp_path, templates):
    """The short cell end to end: CSV, PNG, series, JSON; the path buckles (pcr from the path)."""
    design = tmp_path / "short.yaml"
    text = (templates / "paper_L36.yaml").read_text().replace("L: 36 ", "L: 12 ")
    design.write_text(text + "actuation: {object_diameter: 17.5}\n")
    out = tmp_path / "inflate"
    args = [
        "inflate",
        str(design),
        "-o",
        str(out),
        "--periodic",
        "--json",
        "--to-volume",
        "60",
        "--stop-at-pcr",
    ]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout[res.stdout.index("{") :])
    rows = list(csv.DictReader((out / "pv.csv").open()))
    assert len(rows) == len(data["steps"]) >= 5
    assert (out / "pv.png").stat().st_size > 0
    pvd = (out / "pv_states.pvd").read_text()
    assert pvd.count("<DataSet") == len(rows)
    assert data["pcr_kpa"] is not None and data["pattern"] is not None
    assert len(data["cells"]) == 4
    assert isinstance(data["imperfection"]["pattern"], str) and len(data["imperfection"]["cells_n"]) == 4
    bore = 2 * 10.0 - 1.5
    for c in data["cells"]:
        assert len(c["min_width_mm"]) == len(c["max_width_mm"]) == len(data["steps"])
        assert c["min_width_mm"][0] == pytest.approx(bore, rel=0.01)  # the imperfection: 0.01 h
        # squeezed by the cavity pressure, then buckled: the pore closes in one direction
        assert c["min_width_mm"][-1] < 0.97 * c["min_width_mm"][0]
        assert c["max_width_mm"][-1] >= c["min_width_mm"][-1]
        assert c["object_diameter_mm"] == 17.5
        p = [s["p_kpa"] for s in data["steps"]]
        if c["contact_kpa"] is not None:  # the onset lies inside the path, where the width crosses 17.5
            k = next(k for k, w in enumerate(c["inscribed_mm"]) if w <= 17.5)
            assert min(p[k - 1], p[k]) - 1e-9 <= c["contact_kpa"] <= max(p[k - 1], p[k]) + 1e-9
    assert data["design_key"] == load_design(design).inflation_key()  # what --onsets checks
    assert (out / "pores.png").stat().st_size > 0
    assert len(list(csv.DictReader((out / "pores.csv").open()))) == 4 * len(rows)
    # validate/onset_diameters.py reads the same onsets back from the CSV files
    script = runpy.run_path(str(Path(__file__).resolve().parents[1] / "validate" / "onset_diameters.py"))
    p_kpa, inscribed, keep = script["read_run"](out)
    for c in data["cells"]:
        again = pores.contact_onset(p_kpa[keep], inscribed[(c["row"], c["col"])][keep], 17.5)
        assert again == (None if c["contact_kpa"] is None else pytest.approx(c["contact_kpa"], abs=1e-4))


@pytest.mark.slow
def test_a_snap_back_the_path_cannot_pass_stops_it_with_the_reason(short_cell, monkeypatch):
    """The short cell's volume turns back after its pressure maximum (a snap-back) and its path
    does not come back past that volume soon: after SNAP_STEPS states on the unstable branches
    the run stops, says where and why, and keeps its states; the volume-controlled reading marks
    the states after the turn. The jump at fixed volume is tried first: its descent comes to rest
    on a saddle (an equilibrium at the volume whose tangent at fixed volume has negative
    eigenvalues: docs/inflate.md), which is no state the experiment rests in, so with one descent
    allowed the jump fails; that is a note, not a silent fallback."""
    from sponge_fab.solve import inflate as inflate_module

    monkeypatch.setattr(inflate_module, "SNAP_STEPS", 8)
    monkeypatch.setattr(inflate_module, "JUMP_STAGES", 1)  # the default's two more take 20 min
    design, body, _ = short_cell
    # 0.01 h: the amplitude at which this cell's volume turns back (docs/inflate.md)
    r = inflate(design, periodic=True, body=body, to_volume_mm3=60000.0, imperfection_h=0.01)
    assert "snap-back" in r.stopped and "did not return past it in 8 steps" in r.stopped, r.stopped
    keep = volume_controlled(r.points)
    assert keep[:-8].all() and not keep[-8:].any()  # the last 8 states lie past the turn
    top = r.points[-9]
    assert all(pt.dv_mm3 <= top.dv_mm3 for pt in r.points[-8:])
    # pcr: the pressure at the largest volume, where the experiment jumps (the pressure falls by
    # the rule's 0.5 % only on the branches after the turn, so it is no maximum)
    assert r.pcr is not None and r.pcr.rule == "snap-back" and r.pcr.p_mpa == pytest.approx(top.p_mpa)
    assert r.snaps == [] and any("did not return to it" in n for n in r.notes)
    (tried,) = r.jumps
    assert "still unstable at fixed volume" in tried["failed"]
    assert tried["dv_mm3"] == pytest.approx(top.dv_mm3)
    (stage,) = tried["stages"]  # an equilibrium at the turn's volume, a saddle there
    assert stage["fixed_volume_eigenvalues"][0] < 0 < stage["distance"]
    assert any(n.startswith("the jump at fixed volume after dV") and "failed" in n for n in r.notes)


@pytest.mark.slow
def test_halving_the_step_changes_pcr_by_under_one_percent(short_cell):
    design, body, _ = short_cell
    kw = {
        "periodic": True,
        "body": body,
        "to_volume_mm3": 60000.0,
        "stop_at_pcr": True,
        "imperfection_h": 0.01,
    }
    full = inflate(design, **kw)
    half = inflate(design, step_scale=0.5, **kw)
    assert full.pcr_kpa is not None and half.pcr_kpa is not None, (full.notes, half.notes)
    assert abs(half.pcr_kpa / full.pcr_kpa - 1) < 0.01


def test_periodic_inflation_of_a_design_with_several_walls_names_its_cell(templates, tmp_path):
    """Issue 39 (3): `inflate --periodic` on fluidic2x1 built the supercell of cell (0,0) (h 2.5)
    while pv.png and the target volume used the thin cell's 0.63 kPa, and exited 0. Now it is
    refused in one line unless --cell says which cell, and then every number is that cell's."""
    from sponge_fab.analytical import predict
    from sponge_fab.cli.inflate import periodic_cell

    out = tmp_path / "out"
    res = CliRunner().invoke(
        app, ["inflate", str(templates / "fluidic2x1.yaml"), "-o", str(out), "--periodic"]
    )
    assert (
        res.exit_code == 2
        and "2 wall thicknesses (1.5, 2.5 mm)" in res.stderr
        and "--cell ROW,COL" in res.stderr
    )
    assert not out.exists()
    design = load_design(templates / "fluidic2x1.yaml")
    for col in (0, 1):
        cell = periodic_cell(design, True, f"0,{col}")
        assert {h for row in cell.h for h in row} == {design.h[0][col]}
        assert min(c.pcr_kpa for c in predict(cell)) == pytest.approx(predict(design)[col].pcr_kpa)
    assert periodic_cell(design, False, None) is design
    with pytest.raises(DesignError, match="only with --periodic"):
        periodic_cell(design, False, "0,1")
    with pytest.raises(DesignError, match="no such cell; rows 0-0, cols 0-1"):
        periodic_cell(design, True, "1,0")
