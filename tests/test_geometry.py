"""The body is the shape the design describes: volume, cavity, size, topology, per-cell walls."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from sponge_fab.design import design_from_dict, load_design
from sponge_fab.geometry import (
    body_bounds,
    body_manifold,
    body_mesh,
    body_solid,
    body_volume_mm3,
    cavity_mesh,
    cavity_volume_mm3,
    face_names,
    segments,
    to_trimesh,
)
from sponge_fab.geometry.mesh import circle

TEMPLATE_NAMES = ["paper_L25", "paper_L36", "paper_L46", "gripper4x2", "fluidic2x1"]
REL_TOL = 0.005  # the bound on tessellated volumes

CHECKERBOARD = yaml.safe_load((Path(__file__).parent / "data" / "checker3x3.yaml").read_text())


def _designs(templates):
    return {
        **{n: load_design(templates / f"{n}.yaml") for n in TEMPLATE_NAMES},
        "checkerboard": design_from_dict(CHECKERBOARD),
    }


@pytest.fixture(scope="module")
def designs(templates):
    return _designs(templates)


@pytest.mark.parametrize("name", [*TEMPLATE_NAMES, "checkerboard"])
def test_body_and_cavity_volume_match_closed_form(designs, name, report):
    design = designs[name]
    mesh = body_mesh(design)
    assert mesh.is_volume
    rel = mesh.volume / body_volume_mm3(design) - 1
    cav = cavity_mesh(design)
    rel_cav = cav.volume / cavity_volume_mm3(design) - 1
    report(
        f"{name}: body {body_volume_mm3(design):.0f} mm3, mesh {100 * rel:+.4f} %; cavity "
        f"{cavity_volume_mm3(design):.0f} mm3, mesh {100 * rel_cav:+.4f} %"
    )
    assert abs(rel) < REL_TOL
    assert cav.is_volume and abs(rel_cav) < REL_TOL
    # inscribed polygons: the mesh cavity is larger than the true one, never smaller
    assert rel_cav > 0


@pytest.mark.parametrize("name", [*TEMPLATE_NAMES, "checkerboard"])
def test_exact_solid_matches_closed_form_and_bounds(designs, name):
    design = designs[name]
    solid = body_solid(design)
    assert solid.isValid()
    assert solid.Volume() == pytest.approx(body_volume_mm3(design), rel=1e-9)
    bb = solid.BoundingBox()
    lo, hi = body_bounds(design)
    assert (bb.xmin, bb.ymin, bb.zmin) == pytest.approx(lo, abs=1e-6)
    assert (bb.xmax, bb.ymax, bb.zmax) == pytest.approx(hi, abs=1e-6)
    mesh_lo, mesh_hi = body_mesh(design).bounds
    assert tuple(mesh_lo) == pytest.approx(lo, abs=1e-6)
    assert tuple(mesh_hi) == pytest.approx(hi, abs=1e-6)


def test_bounds_are_the_walled_block_plus_the_boss(designs):
    # gripper4x2: 4 x 2 cells of d = 30, a = 3, L = 35, t = 3, inlet on -x with a 4 mm tube
    design = designs["gripper4x2"]
    lo, hi = body_bounds(design)
    boss = 2.5 * 4.0
    assert lo == pytest.approx((-3 - boss, -3, 0))
    assert hi == pytest.approx((4 * 30 + 3, 2 * 30 + 3, 35 + 6))
    sx, sy, sz = design.outer_size
    assert (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) == pytest.approx((sx + boss, sy, sz))


def test_closed_form_by_hand():
    """One cell, push-fit inlet: the closed form written out independently of volumes.py."""
    design = design_from_dict(
        {
            "name": "one",
            "material": "elite-double-8",
            "rows": 1,
            "cols": 1,
            "d": 30,
            "R": 10,
            "L": 20,
            "t": 3,
            "a": 3,
            "h": 2,
            "inlet": {"fitting": "push-fit", "tube_od": 4},
        }
    )
    pi = math.pi
    block = 36 * 36 * 26
    cavity = 20 * (30 * 30 - pi * 11**2)
    pore = pi * 9**2 * 26
    bore_in_wall = pi * 1**2 * 3
    # boss r = 4 over 10 mm, socket r = 1.9 over the outer 8 mm, bore r = 1 over the first 2 mm
    fitting = pi * 4**2 * 10 - pi * 1.9**2 * 8 - pi * 1**2 * 2
    assert cavity_volume_mm3(design) == pytest.approx(cavity, rel=1e-12)
    assert body_volume_mm3(design) == pytest.approx(block - cavity - pore - bore_in_wall + fitting, rel=1e-12)
    assert body_solid(design).Volume() == pytest.approx(body_volume_mm3(design), rel=1e-9)


@pytest.mark.parametrize("name", ["paper_L25", "gripper4x2", "fluidic2x1", "checkerboard"])
def test_topology_one_shell_every_pore_open_cavity_reached_by_the_bore(designs, name):
    """Each pore is a through-hole (+1 genus), each cylinder wall a post through the cavity
    (+1), and the bore joins the cavity's surface to the outer one: genus 2 * cells, one shell.
    A pore that did not go through, or a cavity not reached by the bore, changes these."""
    design = designs[name]
    solid = body_manifold(design)
    assert solid.genus() == 2 * design.rows * design.cols
    assert body_mesh(design).body_count == 1


def test_checkerboard_walls_are_per_cell(designs):
    design = designs["checkerboard"]
    solid = body_solid(design)
    names = face_names(design, solid)
    for cell in design.cells:
        (pore,) = names[f"pore_r{cell.row}_c{cell.col}"]
        (shell,) = names[f"shell_r{cell.row}_c{cell.col}"]
        assert pore._geomAdaptor().Cylinder().Radius() == pytest.approx(design.R - cell.h / 2)
        assert shell._geomAdaptor().Cylinder().Radius() == pytest.approx(design.R + cell.h / 2)
    assert {c.h for c in design.cells} == {1.5, 2.5}


@pytest.mark.parametrize("side", ["-x", "+x", "-y", "+y"])
@pytest.mark.parametrize("fitting", ["barb", "push-fit"])
def test_inlet_on_every_side_and_fitting(side, fitting):
    design = design_from_dict(
        {
            **CHECKERBOARD,
            "rows": 2,
            "cols": 2,
            "h": 1.5,
            "inlet": {"side": side, "fitting": fitting, "offset": -3, "z": -4},
        }
    )
    mesh = body_mesh(design)
    assert mesh.is_volume and mesh.body_count == 1
    assert abs(mesh.volume / body_volume_mm3(design) - 1) < REL_TOL
    lo, hi = body_bounds(design)
    assert tuple(mesh.bounds[0]) == pytest.approx(lo, abs=1e-6)
    assert tuple(mesh.bounds[1]) == pytest.approx(hi, abs=1e-6)
    assert body_manifold(design).genus() == 8


def test_same_design_same_mesh(designs):
    a, b = body_mesh(designs["checkerboard"]), body_mesh(designs["checkerboard"])
    assert (a.vertices == b.vertices).all() and (a.faces == b.faces).all()


@pytest.mark.parametrize("radius", [0.5, 3.0, 10.0, 40.0, 200.0])
def test_segments_keep_the_chordal_tolerance(radius):
    tol = 0.005
    n = segments(radius, tol)
    assert n % 4 == 0 and 64 <= n <= 1024
    sagitta = radius * (1 - math.cos(math.pi / n))
    assert sagitta <= tol or n == 1024
    pts = circle(0.0, 0.0, radius, n)
    assert pts[0] == pytest.approx((radius, 0.0))


@pytest.mark.parametrize("side", ["-x", "+y"])
@pytest.mark.parametrize(("z", "offset"), [(13.0, 0.0), (-13.0, 26.0), (0.0, -26.0)])
def test_inlet_at_the_edge_of_its_allowed_range(side, z, offset):
    """The boss touching the top or bottom face (|z| + boss_d/2 = L/2 + t) or the end of the
    array (|offset| + boss_d/2 = wall length / 2): tangent contacts, still one clean volume."""
    design = design_from_dict(
        {
            **CHECKERBOARD,
            "rows": 2,
            "cols": 2,
            "h": 1.5,
            "L": 30,
            "t": 2,
            "inlet": {"side": side, "z": z, "offset": offset},
        }
    )
    solid = body_manifold(design)
    mesh = to_trimesh(solid)
    assert mesh.is_volume and mesh.body_count == 1 and solid.genus() == 8
    assert abs(mesh.volume / body_volume_mm3(design) - 1) < REL_TOL
    exact = body_solid(design)
    assert exact.isValid() and exact.Volume() == pytest.approx(body_volume_mm3(design), rel=1e-9)


def test_manifold_api_bridges_both_majors():
    """The two calls whose spelling changed in manifold3d 4 (FillRule, compose) give the solids
    their closed forms say, on whichever major is installed."""
    import manifold3d as mf
    import numpy as np

    from sponge_fab.geometry.manifold_api import disjoint_union, section

    square = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)])
    hole = np.array([(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0)])  # counter-clockwise, like the outline
    assert section([square, hole], even_odd=True).area() == pytest.approx(16.0 - 4.0)
    assert section([square, hole]).area() == pytest.approx(16.0)  # positive rule: the hole fills
    cubes = [mf.Manifold.cube((1.0, 1.0, 1.0)).translate((3.0 * k, 0.0, 0.0)) for k in range(3)]
    union = disjoint_union(cubes)
    assert union.volume() == pytest.approx(3.0) and len(union.decompose()) == 3
    assert disjoint_union([]).is_empty()
