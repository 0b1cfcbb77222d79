"""Casting molds: every part is a volume, the parts fit together without touching where they
must not, enclose exactly the body's tray and top plate, come out of the cast without undercuts,
fit the bed, and carry the per-cell radii the design asks for, measured on the written files."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import manifold3d as mf
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sponge_fab.casting import build_molds, plan, run_all
from sponge_fab.casting import checks as ck
from sponge_fab.casting import features as ft
from sponge_fab.casting.export import CASTING_TEXT, export_molds
from sponge_fab.casting.layout import tray_layout
from sponge_fab.casting.strategy import two_pour
from sponge_fab.cli.app import app
from sponge_fab.design import design_from_dict, load_design
from sponge_fab.errors import DesignError
from sponge_fab.export import read_manifest, read_mesh
from sponge_fab.geometry import body_manifold, body_volume_mm3
from sponge_fab.geometry.layout import pores
from sponge_fab.geometry.mesh import to_trimesh
from sponge_fab.profiles import load_profile

CHECKER = {
    "name": "checker2x2",
    "material": "elite-double-8",
    "rows": 2,
    "cols": 2,
    "d": 24,
    "R": 8,
    "L": 20,
    "t": 2.5,
    "a": 3,
    "h": [[1.2, 2.0], [2.0, 1.2]],
    "inlet": {"side": "-y", "offset": 2, "tube_od": 3},
    "process": "fdm-0.4",
}
FILE_TOL_MM = 2e-3  # float32 STL coordinates and 3MF's 6 decimals, well below any feature


@pytest.fixture(scope="module")
def checker():
    return design_from_dict(CHECKER)


@pytest.fixture(scope="module")
def gripper(templates):
    return load_design(templates / "gripper4x2.yaml")


@pytest.fixture(scope="module")
def molds(gripper):
    return build_molds(gripper)


@pytest.fixture(scope="module")
def gripper_checks(gripper, molds):
    return run_all(gripper, molds)


@pytest.fixture(scope="module")
def out(checker, tmp_path_factory):
    out = tmp_path_factory.mktemp("molds") / "checker"
    export_molds(checker, out, body_formats=("stl",))
    return out


def _from_file(path, transform) -> mf.Manifold:
    """A written mesh, read back and carried by ``transform`` (4x4), as a manifold solid."""
    mesh = read_mesh(path)
    mesh.apply_transform(np.asarray(transform))
    solid = mf.Manifold(
        mf.Mesh(
            vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
            tri_verts=np.asarray(mesh.faces, dtype=np.uint32),
        )
    )
    assert solid.status() == mf.Error.NoError, path
    return solid


def _of(checks, name):
    return [c for c in checks if c.name == name]


# -- every part is a volume; nothing overlaps; clearance and keys ---------------------------------


def test_every_part_is_a_volume(molds, gripper_checks, out):
    assert {p.name for p in molds.parts} == {"tray_lid", "tray_core", "inlet_pin", "top_plate"}
    vols = _of(gripper_checks, "is_volume")
    assert len(vols) == 4 and all(c.status == "pass" and c.value > 0 for c in vols)
    for entry in read_manifest(out)["parts"]:
        for rel in entry["files"].values():
            mesh = read_mesh(out / rel)
            assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, rel


def test_no_two_parts_and_no_part_and_the_cast_overlap(molds, gripper_checks, report):
    found = _of(gripper_checks, "interference")
    # tray: 3 pairs + 3 part/cast; top plate: 1 part/cast; bond: mold B against plate and tray
    assert len(found) == 9
    worst = max(c.value for c in found)
    report(
        f"gripper4x2 molds: worst overlap in cast pose {worst:.2e} mm^3 "
        f"(tolerance {ck.INTERFERENCE_TOL_MM3} mm^3)"
    )
    assert all(c.status == "pass" for c in found)
    # and the check can fail: the core pushed down 1 mm into the lid overlaps
    lid, core = (p for p in molds.parts if p.name in ("tray_lid", "tray_core"))
    assert (lid.solid ^ core.solid.translate((0, 0, -1.0))).volume() > 1.0


def test_mating_parts_keep_their_clearance_and_the_keys_register(molds, gripper_checks):
    clear = _of(gripper_checks, "clearance")
    # lid/core, pin/lid, pin/core, and mold B's alignment pins in the cured tray's pores
    assert len(clear) == 4 and all(c.status == "pass" for c in clear)
    plate = next(p for p in molds.parts if p.name == "top_plate")
    shifted = plate.solid.translate((2 * molds.profile.clearance_mm + 0.1, 0, 0))
    assert (shifted ^ molds.pour("tray").cast).volume() > 1.0  # the alignment pins do register
    (reg,) = _of(gripper_checks, "registration")
    assert reg.status == "pass" and reg.value > 1.0


def test_keys_cannot_be_matched_turned_or_mirrored(gripper, checker):
    for design in (gripper, checker):
        lay = tray_layout(design, load_profile(design.process))
        x0, y0, x1, y1 = lay.outline
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        keys = {(round(x, 6), round(y, 6)) for x, y in lay.keys}
        for fx, fy in ((-1, -1), (-1, 1), (1, -1)):  # half turn, mirror in x, mirror in y
            moved = {(round(cx + fx * (x - cx), 6), round(cy + fy * (y - cy), 6)) for x, y in keys}
            assert moved != keys


# -- the enclosed space is the body's tray and top plate ------------------------------------------


@pytest.mark.parametrize("design_name", ["gripper", "checker"])
def test_enclosed_space_is_the_body_region(design_name, request, report):
    design = request.getfixturevalue(design_name)
    molds = build_molds(design)
    body = body_manifold(design)
    z_open = design.t + design.L
    slab = ft.box((-1e3, -1e3, z_open), (1e3, 1e3, 1e3))
    regions = {"tray": body - slab, "top-plate": body ^ slab}
    assert plan.tray_volume_mm3(design) + plan.top_plate_volume_mm3(design) == pytest.approx(
        body_volume_mm3(design), rel=1e-12
    )
    # The core's draft (nominal at mid-height) moves the side walls' inner faces by up to
    # +-(L/2) tan(draft): two thin wedges per face, perimeter * L * delta / 2 in all, the same
    # volume added as removed. The top plate's pins lean the same way over t.
    k = math.tan(math.radians(molds.profile.draft_deg))
    ring = sum(2 * math.pi * p.r_in for p in pores(design))
    wedges = {
        "tray": 2 * (design.cols + design.rows) * design.d * design.L * (design.L / 2 * k) / 2,
        "top-plate": ring * design.t * (design.t / 2 * k) / 2,
    }
    for pour, region in regions.items():
        space = ck.enclosed_space(design, molds, pour)
        nominal = molds.pour(pour).nominal_volume_mm3
        rel = space.volume() / nominal - 1
        mismatch = ((space - region) + (region - space)).volume()
        report(
            f"{design.name} {pour}: enclosed {100 * rel:+.3f} % from the closed form; shape differs "
            f"from the body region by {100 * mismatch / nominal:.3f} % of its volume, of which the "
            f"draft wedges are {100 * wedges[pour] / nominal:.3f} %"
        )
        assert abs(region.volume() / nominal - 1) < 0.005
        assert abs(rel) < ck.ENCLOSED_REL_TOL
        assert abs(mismatch - wedges[pour]) < 0.005 * nominal


def test_written_parts_put_back_by_cast_transform_enclose_the_tray(checker, out):
    man = read_manifest(out)
    molds = {e["name"]: e for e in man["parts"] if e["role"] == "mold"}
    tray = [
        _from_file(out / e["files"]["3mf"], e["cast_transform"])
        for e in molds.values()
        if e["pour"] == "tray"
    ]
    assert len(tray) == 3
    built = build_molds(checker)
    for entry in molds.values():
        part = next(p for p in built.parts if f"{checker.name}_{p.name}" == entry["name"])
        back = _from_file(out / entry["files"]["stl"], entry["cast_transform"])
        assert ((back - part.solid) + (part.solid - back)).volume() < 1e-4 * part.solid.volume()
    assembly = ft.union(tray)
    lo, hi = np.array(assembly.bounding_box()[:3]), np.array(assembly.bounding_box()[3:])
    space = (ft.box(tuple(lo - 1), tuple(hi + 1)) - assembly) ^ ck.region_box(checker, "tray")
    assert space.volume() == pytest.approx(plan.tray_volume_mm3(checker), rel=ck.ENCLOSED_REL_TOL)
    # around the body's tray (the written body less its top plate): nothing overlaps it but the
    # upper half of the core's draft wedges
    z_open = checker.t + checker.L
    body = _from_file(out / f"{checker.name}_body.stl", np.eye(4)) - ft.box(
        (-1e3, -1e3, z_open), (1e3, 1e3, 1e3)
    )
    k = math.tan(math.radians(built.profile.draft_deg))
    wedge = 2 * (checker.cols + checker.rows) * checker.d * (checker.L / 2) * (checker.L / 2 * k) / 2
    for name, entry in molds.items():
        if entry["pour"] == "tray":
            overlap = (_from_file(out / entry["files"]["3mf"], entry["cast_transform"]) ^ body).volume()
            want = wedge if name.endswith("tray_core") else 0.0
            assert overlap == pytest.approx(want, abs=0.02 * wedge), name


# -- withdrawal -----------------------------------------------------------------------------------


def test_every_part_comes_out_along_its_pull(molds, gripper_checks):
    found = _of(gripper_checks, "withdrawal")
    assert {c.subject.split(" along")[0] for c in found} == {
        "tray: inlet_pin",
        "tray: tray_lid",
        "tray: tray_core",
        "top-plate: top_plate",
    }
    assert all(c.status == "pass" for c in found)


def test_withdrawal_check_finds_undercuts(molds):
    tray = molds.pour("tray").cast
    lid = next(p for p in molds.parts if p.name == "tray_lid")
    assert ck.undercut_points(lid.solid, np.array((0.0, 0.0, 1.0)), tray, 200.0, n=500) > 0
    # a flared pin (wider at its tip) cannot leave its hole
    flared = ft.pin(0, 0, 0, 20, 3.0, 4.0)
    block = ft.box((-8, -8, 5), (8, 8, 20)) - flared
    assert ck.undercut_points(flared, np.array((0.0, 0.0, -1.0)), block, 50.0, n=500) > 0
    straight = ft.pin(0, 0, 0, 20, 4.0, 3.0)
    block = ft.box((-8, -8, 5), (8, 8, 20)) - straight
    assert ck.undercut_points(straight, np.array((0.0, 0.0, -1.0)), block, 50.0, n=500) == 0


# -- print pose and bed ---------------------------------------------------------------------------


def test_parts_lie_flat_on_the_bed_without_overhangs(molds, report):
    bed = load_profile("fdm-0.4").bed_mm
    for part in molds.parts:
        mesh = to_trimesh(part.print_solid())
        lo, hi = mesh.bounds
        assert lo == pytest.approx((0, 0, 0), abs=1e-9) and all(hi <= np.array(bed))
        nz, cz = mesh.face_normals[:, 2], mesh.triangles_center[:, 2]
        footprint = (hi[0] - lo[0]) * (hi[1] - lo[1])
        on_bed = mesh.area_faces[(nz < -0.999) & (cz < 1e-6)].sum()
        overhang = mesh.area_faces[(nz < -math.cos(math.radians(45))) & (cz > 1e-6)].sum()
        report(
            f"{part.name}: {100 * on_bed / footprint:.0f} % of its footprint on the bed, "
            f"{overhang:.1f} mm^2 overhanging > 45 deg"
        )
        assert on_bed > 0.5 * footprint if part.name != "inlet_pin" else on_bed > 0.3 * footprint
        assert overhang < 0.001 * footprint


def test_tray_core_needs_no_support_anywhere(molds, report):
    """The core prints upside down: the inlet pin's horizontal socket would have a flat half-bore
    roof (r = 1.25 mm) there; its teardrop point leaves no face steeper than 44 degrees."""
    core = next(p for p in molds.parts if p.name == "tray_core")
    mesh = to_trimesh(core.print_solid())
    nz, cz = mesh.face_normals[:, 2], mesh.triangles_center[:, 2]
    steep = (nz < -math.cos(math.radians(44))) & (cz > 1e-6)
    report(f"tray_core: {mesh.area_faces[steep].sum():.4f} mm^2 of overhang steeper than 44 deg")
    assert mesh.area_faces[steep].sum() == 0.0


def test_cast_transform_is_the_inverse_rigid_print_pose(molds):
    for part in molds.parts:
        m = part.cast_transform
        assert m[3].tolist() == [0, 0, 0, 1]
        assert m[:3, :3] @ m[:3, :3].T == pytest.approx(np.eye(3), abs=1e-12)
        assert np.linalg.det(m[:3, :3]) == pytest.approx(1.0)
        back = part.print_solid().transform(m[:3, :])
        assert ((back - part.solid) + (part.solid - back)).volume() < 1e-6 * part.solid.volume()


def test_too_large_a_design_is_refused_naming_part_and_bed(monkeypatch):
    """Refused by the numbers (casting.layout.check_moldable), before any part is made: a 64 x 64
    design was refused only after 68 s of work (issue 40, 11)."""
    import sponge_fab.casting.strategy as strategy

    big = design_from_dict({**CHECKER, "name": "big8", "rows": 8, "cols": 8, "h": 1.5})

    def no_parts(*args):
        raise AssertionError("the parts were made")

    monkeypatch.setitem(strategy.STRATEGIES, "two-pour", no_parts)
    with pytest.raises(
        DesignError,
        match=r"rows = 8, cols = 8, d = [0-9.]+ mm: mold part tray_lid is at least [0-9.]+ x [0-9.]+ x "
        r"[0-9.]+ mm, which does not fit the bed of process 'fdm-0\.4' \(220 x 220 x 250 mm\)",
    ):
        build_molds(big)


def test_a_part_is_turned_on_the_bed_when_that_makes_it_fit(gripper):
    part = next(p for p in build_molds(gripper).parts if p.name == "tray_lid")
    x, y, z = part.print_size_mm()
    narrow = load_profile("fdm-0.4").model_copy(update={"bed_mm": (y + 1, x + 1, z + 1)})
    turned = ck.place_on_bed(part, narrow)
    tx, ty, tz = turned.print_size_mm()
    assert (tx, ty, tz) == pytest.approx((y, x, z))
    assert turned.print_solid().bounding_box()[:3] == pytest.approx((0, 0, 0), abs=1e-9)


def test_inlet_boss_above_the_tray_face_is_refused():
    high = {**CHECKER, "L": 20, "t": 3, "inlet": {"side": "-x", "z": 8, "tube_od": 4}}
    with pytest.raises(DesignError, match=r"inlet\.z = 8 mm: the boss .* above the tray's open face"):
        build_molds(design_from_dict(high))


def test_a_wall_thinner_than_the_process_casts_is_a_warning(checker):
    thin = design_from_dict({**CHECKER, "h": 0.8})
    (warn,) = ck.cast_wall(thin, build_molds(thin))
    assert warn.status == "warn" and warn.value == pytest.approx(0.8) and warn.limit == 1.0
    (ok,) = ck.cast_wall(checker, build_molds(checker))
    side_top = 3 - 10 * math.tan(math.radians(1.5))  # a less the core's draft at the top
    assert ok.status == "pass" and ok.value == pytest.approx(min(1.2, side_top, 2.5))


def test_a_core_too_thin_to_print_is_refused():
    dense = {**CHECKER, "d": 18, "R": 8, "h": 1.5}  # valid body, 0.5 mm of core between holes
    with pytest.raises(
        DesignError,
        match=r"h\[0\]\[0\] = 1.5 mm: the cavity core .* 0.50 mm, thinner than "
        r"the 0.8 mm process 'fdm-0.4' can print",
    ):
        build_molds(design_from_dict(dense))
    with pytest.raises(DesignError, match=r"h\[0\]\[0\] = 0.2 mm: not thicker than the clearance_mm"):
        build_molds(design_from_dict({**CHECKER, "h": 0.2}))


@pytest.mark.parametrize(
    "inlet",
    [
        {"side": "-x", "offset": -3, "z": -2, "fitting": "barb", "tube_od": 4},
        {"side": "+x", "offset": 4, "fitting": "push-fit", "tube_od": 4},
        {"side": "+y", "z": 2, "fitting": "push-fit", "tube_od": 3},
    ],
)
def test_every_inlet_side_and_fitting_molds_cleanly(inlet):
    design = design_from_dict({**CHECKER, "rows": 1, "h": {"cols": [1.2, 2.0]}, "inlet": inlet})
    molds = build_molds(design)
    found = run_all(design, molds)
    assert [c for c in found if c.status == "fail"] == []
    pin = next(p for p in molds.parts if p.name == "inlet_pin")
    assert pin.pull == pytest.approx(
        {"-x": (-1, 0, 0), "+x": (1, 0, 0), "-y": (0, -1, 0), "+y": (0, 1, 0)}[inlet["side"]]
    )


@st.composite
def _designs(draw):
    rows, cols = draw(st.integers(1, 2)), draw(st.integers(1, 3))
    R = draw(st.floats(4.0, 10.0))
    h = [[draw(st.floats(0.8, 0.3 * R)) for _ in range(cols)] for _ in range(rows)]
    d = 2 * R + max(map(max, h)) + draw(st.floats(1.5, 10.0))
    L = draw(st.floats(12.0, 45.0))
    tube = draw(st.sampled_from([3.0, 4.0]))
    return {
        "name": "prop",
        "material": "elite-double-8",
        "rows": rows,
        "cols": cols,
        "d": d,
        "R": R,
        "L": L,
        "t": draw(st.floats(1.5, 4.0)),
        "a": draw(st.floats(2.0, 5.0)),
        "h": h,
        "process": draw(st.sampled_from(["fdm-0.4", "resin"])),
        "inlet": {
            "side": draw(st.sampled_from(["-x", "+x", "-y", "+y"])),
            "tube_od": tube,
            "fitting": draw(st.sampled_from(["barb", "push-fit"])),
            "z": draw(st.floats(-0.15, 0.15)) * L,
        },
    }


@settings(max_examples=6, deadline=None, derandomize=True)
@given(_designs())
def test_any_moldable_design_passes_every_check(spec):
    try:
        design = design_from_dict(spec)
        molds = build_molds(design)
    except DesignError as exc:  # refused: one line naming the value and the rule
        assert "\n" not in str(exc) and " mm" in str(exc)
        return
    found = run_all(design, molds)
    assert [(c.name, c.subject, c.value) for c in found if c.status == "fail"] == []


# -- the per-cell radii, measured on the written files ----------------------------------------------


def _loop_radii(solid: mf.Manifold, z: float, centres):
    """Max vertex distance of the loop around each centre in the section at height z."""
    loops = [np.asarray(p) for p in solid.slice(z).to_polygons()]
    out = []
    for x, y in centres:
        best = min(loops, key=lambda lp: np.hypot(*(lp.mean(axis=0) - (x, y))))
        assert np.hypot(*(best.mean(axis=0) - (x, y))) < 0.05
        out.append(np.hypot(best[:, 0] - x, best[:, 1] - y).max())
    return np.array(out)


def test_pins_and_holes_have_the_radii_the_design_asks_for(checker, out, report):
    man = read_manifest(out)
    parts = {e["name"].removeprefix(f"{checker.name}_"): e for e in man["parts"] if e["role"] == "mold"}
    cells = pores(checker)
    centres = [(p.x, p.y) for p in cells]
    r_in = np.array([p.r_in for p in cells])
    r_out = np.array([p.r_out for p in cells])
    assert len(set(np.round(r_in, 6))) == 2  # a checkerboard: two radii
    z_mid = checker.t + checker.L / 2
    lid = _from_file(out / parts["tray_lid"]["files"]["stl"], parts["tray_lid"]["cast_transform"])
    core = _from_file(out / parts["tray_core"]["files"]["stl"], parts["tray_core"]["cast_transform"])
    plate = _from_file(out / parts["top_plate"]["files"]["3mf"], parts["top_plate"]["cast_transform"])
    pins = _loop_radii(lid, z_mid, centres)
    holes = _loop_radii(core, z_mid, centres)
    plate_pins = _loop_radii(plate, checker.L + 1.5 * checker.t, centres)
    report(
        f"checker2x2 pins: {np.round(pins, 4).tolist()} mm (asked {r_in.tolist()}); core holes "
        f"{np.round(holes, 4).tolist()} mm (asked {r_out.tolist()})"
    )
    assert pins == pytest.approx(r_in, abs=FILE_TOL_MM)
    assert holes == pytest.approx(r_out, abs=FILE_TOL_MM)
    assert (holes - pins) == pytest.approx([c.h for c in checker.cells], abs=2 * FILE_TOL_MM)
    assert plate_pins == pytest.approx(r_in, abs=FILE_TOL_MM)  # nominal at the plate's mid-thickness
    # the pins stay straight (pin_draft_deg = 0): same radius near both ends of the cylinder
    assert _loop_radii(lid, checker.t + 0.5, centres) == pytest.approx(r_in, abs=FILE_TOL_MM)
    assert _loop_radii(lid, checker.t + checker.L - 0.5, centres) == pytest.approx(r_in, abs=FILE_TOL_MM)


def test_drafted_pins_keep_the_wall_thickness(checker, report):
    profile = load_profile("fdm-0.4").model_copy(update={"pin_draft_deg": 1.5})
    molds = two_pour(checker, profile)
    lid = next(p for p in molds.parts if p.name == "tray_lid").solid
    core = next(p for p in molds.parts if p.name == "tray_core").solid
    centres = [(p.x, p.y) for p in pores(checker)]
    h = [c.h for c in checker.cells]
    for z in (checker.t + 0.5, checker.t + checker.L - 0.5):
        assert _loop_radii(core, z, centres) - _loop_radii(lid, z, centres) == pytest.approx(h, abs=1e-6)
    (enc,) = [c for c in ck.enclosed(checker, molds) if c.subject == "tray"]
    report(
        f"checker2x2 with 1.5 deg pin draft: tray enclosed volume {100 * enc.value:+.3f} % "
        f"(status {enc.status})"
    )


# -- manifest, amounts, steps -----------------------------------------------------------------------


def test_manifest_lists_molds_beside_the_body(checker, out):
    man = read_manifest(out)
    roles = [e["role"] for e in man["parts"]]
    assert roles.count("body") == 1 and roles.count("mold") == 4
    listed = {"manifest.json", CASTING_TEXT}
    for e in man["parts"]:
        listed |= set(e["files"].values())
        if e["role"] == "mold":
            assert set(e["files"]) == {"stl", "3mf"}
            assert e["pour"] in {"tray", "top-plate"}
            assert np.array(e["cast_transform"]).shape == (4, 4)
            assert all(s <= b for s, b in zip(e["print_size_mm"], e["bed_mm"], strict=True))
    assert {p.name for p in out.iterdir()} == listed
    casting = man["casting"]
    assert casting["strategy"] == "two-pour" and casting["process"] == "fdm-0.4"
    assert casting["checks_summary"].endswith("0 fail")
    assert [p["name"] for p in casting["pours"]] == ["tray", "top-plate", "bond"]
    assert len(casting["steps"]) >= 10


def test_amounts_follow_volume_margin_and_density(checker, out):
    man = read_manifest(out)
    profile = load_profile("fdm-0.4")
    rho = checker.material.density_g_cm3
    pours = {p["name"]: p for p in man["casting"]["pours"]}
    assert pours["tray"]["volume_mm3"] == pytest.approx(plan.tray_volume_mm3(checker))
    assert pours["top-plate"]["volume_mm3"] == pytest.approx(plan.top_plate_volume_mm3(checker))
    for p in pours.values():
        fill = (p["volume_mm3"] + p["sprue_mm3"]) / 1000
        assert p["fill_ml"] == pytest.approx(fill)
        want = max(fill * (1 + profile.waste_margin), profile.min_batch_g / rho)
        assert p["mix_ml"] == pytest.approx(want) and p["mix_g"] == pytest.approx(want * rho)
        assert p["density_g_cm3"] == rho and p["waste_margin"] == profile.waste_margin
    assert pours["tray"]["sprue_mm3"] > 0
    text = (out / CASTING_TEXT).read_text()
    assert f"{pours['tray']['mix_g']:.1f}" in text and "## Steps" in text


def test_resin_profile_builds_tighter_molds(gripper):
    resin = build_molds(gripper, process="resin")
    fdm = build_molds(gripper)
    assert resin.profile.clearance_mm < fdm.profile.clearance_mm
    size = dict((p.name, p.print_size_mm()) for p in resin.parts)
    assert all(s <= b for s, b in zip(size["tray_lid"], resin.profile.bed_mm, strict=True))
    assert all(c.status != "fail" for c in run_all(gripper, resin))


# -- CLI ------------------------------------------------------------------------------------------


def test_cli_writes_molds(tmp_path, templates):
    out = tmp_path / "fluidic"
    res = CliRunner().invoke(app, ["molds", str(templates / "fluidic2x1.yaml"), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "pour tray: mix" in res.output and "0 fail" in res.output
    assert (out / CASTING_TEXT).is_file() and (out / "fluidic2x1_tray_lid.3mf").is_file()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--strategy", "one-shot"], "strategy 'one-shot': unknown"),
        (["--process", "sls"], "process 'sls': unknown"),
    ],
)
def test_cli_bad_options_exit_2(tmp_path, templates, args, message):
    out = tmp_path / "o"
    res = CliRunner().invoke(app, ["molds", str(templates / "fluidic2x1.yaml"), "-o", str(out), *args])
    assert res.exit_code == 2 and message in res.output and "Traceback" not in res.output
    assert not out.exists()


def test_cli_refuses_an_oversize_design_and_keeps_earlier_output(tmp_path, out):
    big = tmp_path / "big.yaml"
    big.write_text(json.dumps({**CHECKER, "name": "big8", "rows": 8, "cols": 8, "h": 1.5}))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    res = CliRunner().invoke(app, ["molds", str(big), "-o", str(out)])
    assert res.exit_code == 2 and "does not fit the bed" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_failed_check_exits_1_and_writes_nothing(tmp_path, templates, monkeypatch):
    import sponge_fab.casting.export as stage

    def broken(design, molds):
        return [replace(c, status="fail") if c.name == "withdrawal" else c for c in run_all(design, molds)]

    monkeypatch.setattr(stage, "run_all", broken)
    out = tmp_path / "x"
    res = CliRunner().invoke(app, ["molds", str(templates / "fluidic2x1.yaml"), "-o", str(out)])
    assert res.exit_code == 1 and "mold check withdrawal failed" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


MINI = {
    "name": "mini",
    "material": "elite-double-8",
    "rows": 1,
    "cols": 1,
    "d": 11.86,
    "R": 4.44,
    "L": 35,
    "t": 3,
    "a": 3,
    "h": 0.5,
    "inlet": {"tube_od": 2.4},
    "process": "resin",
}


@pytest.mark.parametrize("tube_od", [1.0, 1.6, 2.4, 3.2, 4.0, 6.0])
@pytest.mark.parametrize("process", ["resin", "fdm-0.4"])
def test_the_boss_vent_is_never_tangent_to_the_boss_step(tube_od, process):
    """Issue 40 (7): with tube_od 2.4 and the resin profile the boss vent (r 1 mm at s = 1.4 mm)
    ended exactly on the boss's step face (s = 2.4 mm). The lid touched itself along a line;
    manifold3d 3.x kept it as coincident vertices and mini_tray_lid.stl read back with open edges
    (exit 1 after all the work). The vent's circle now keeps a tenth of its radius off the face,
    on one side or the other, and keeps the process's min_feature_mm of mold against the wall."""
    from sponge_fab.casting.layout import CREST_VENT_SHIFT
    from sponge_fab.geometry.inlet import BARB_BOSS
    from sponge_fab.geometry.layout import inlet_frame

    design = design_from_dict({**MINI, "d": 14, "inlet": {"tube_od": tube_od}, "process": process})
    profile = load_profile(process)
    (centre, r, _), _crest = tray_layout(design, profile).fitting_vents
    frame = inlet_frame(design)
    s = float(np.dot(np.subtract(centre, frame.origin[:2]), frame.axis[:2]))
    step = BARB_BOSS * tube_od
    assert abs(s + r - step) >= CREST_VENT_SHIFT * r - 1e-12
    assert s - r >= profile.min_feature_mm - 1e-12  # mold left between the vent and the wall


def test_the_mini_resin_design_builds_through_export(tmp_path):
    """The issue's shortest failing design, through export and read-back."""
    export_molds(design_from_dict(MINI), tmp_path / "out")
    manifest = read_manifest(tmp_path / "out")
    names = [p["name"] for p in manifest["parts"]]
    assert names == ["mini_body", "mini_tray_lid", "mini_tray_core", "mini_inlet_pin", "mini_top_plate"]


def test_a_design_too_large_for_its_bed_names_the_process_that_fits_and_predict_warns(tmp_path):
    """Issue 39 (9): refused before any CAD, naming the size the molds need and the bundled
    process whose bed takes them; `predict` warns that build and molds will refuse it."""
    from sponge_fab.casting.layout import check_moldable

    wide = design_from_dict(
        {**CHECKER, "name": "wide", "rows": 4, "cols": 7, "d": 26, "h": 1.5, "process": "resin"}
    )
    with pytest.raises(DesignError, match=r"'resin' \(218 x 123 x 250 mm\); process 'fdm-0\.4' fits it"):
        check_moldable(wide, load_profile("resin"))
    check_moldable(wide, load_profile("fdm-0.4"))
    f = tmp_path / "wide.yaml"
    f.write_text(
        json.dumps({**CHECKER, "name": "wide", "rows": 4, "cols": 7, "d": 26, "h": 1.5, "process": "resin"})
    )
    res = CliRunner().invoke(app, ["predict", str(f)])
    assert res.exit_code == 0 and "warning: the molds cannot be made, so build and molds refuse" in res.output


SOAK_DESIGN = {  # the 1,000-design soak's one failure (issue 40): hypothesis's example, as drawn
    "name": "prop",
    "material": "elite-double-8",
    "rows": 7,
    "cols": 2,
    "d": 24.39266017802382,
    "R": 8.289905067866147,
    "L": 39.286518227241686,
    "t": 3.933515770909798,
    "a": 6.8767641196695415,
    "h": [
        [1.875, 1.875],
        [1.1393321423900846, 2.234483640459882],
        [3.1225606664932606, 3.171507377299103],
        [0.5, 2.839708911649761],
        [1.4269067319998539, 3.0667945222111292],
        [3.369282346000614, 0.7780857453932302],
        [3.730457280539766, 2.2125098690219818],
    ],
    "process": "resin",
    "inlet": {"side": "-x", "tube_od": 6.039827595182227, "fitting": "push-fit", "z": -2.294978507127774},
}


def test_a_sample_point_on_a_shared_face_is_not_an_undercut():
    """A surface sample of the cast 5 microns from a pore's rim, moved up into the bottom plate,
    cast its ray along the pin's face: the lid's withdrawal check counted it (1 point) and the
    valid design failed after all the work. A counted point needs its four neighbours too."""
    design = design_from_dict(SOAK_DESIGN)
    molds = build_molds(design)
    assert all(c.status == "pass" for c in ck.withdrawal(molds))
