"""FE validation: closed forms, convergence, post-processing, the CLI, and the published samples.

Only ``test_validate_cli_end_to_end`` runs a real FE case in the default (CI) selection; the
other FE runs are marked slow (``python3 -m pytest tests/test_fe.py -m slow``).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import meshio
import ngsolve as ngs
import numpy as np
import pytest
import scipy.sparse as sp
from typer.testing import CliRunner

from sponge_fab.analytical.shell import mode_pressures, ring_limit
from sponge_fab.cli import app
from sponge_fab.design import design_from_dict, load_design
from sponge_fab.errors import StageError
from sponge_fab.mesh import cavity_surface, maxh_for, mesh_surface, tube_surface
from sponge_fab.solve import analyse
from sponge_fab.solve.buckling import NotDefinite, assemble_forms, definite_shift, free_block, window
from sponge_fab.solve.modes import CellMode, classify, participating, ring_fourier, vertex_displacement
from sponge_fab.solve.result import Convergence, MeshLevel
from sponge_fab.solve.shell import _frame, _stress, shell_space, stiffness

R, H, E, NU = 10.0, 1.5, 0.234, 0.49995  # the published cylinder and the material card's tangent

SMALL = {
    "name": "small1x2",
    "material": "elite-double-8",
    "rows": 1,
    "cols": 2,
    "d": 30,
    "R": 10,
    "L": 36,
    "t": 3,
    "a": 3,
    "h": 1.5,
}


def tube_buckling(length: float, maxh: float, n_modes: int = 6, follower: bool = True):
    """Simply supported tube (u_x = u_y = 0 at both ends, weak axial spring) under external
    follower pressure; returns (pcr in MPa, lobe count of each mode at mid-height)."""
    surface = replace(tube_surface(R, length), thickness_mm={"tube": H})
    shell = mesh_surface(surface, {"tube": maxh}, 2)
    space = shell_space(shell, E, NU, fix_xy_bbnd="end_bottom|end_top")
    # the tube's face normals point outwards; the "cavity" is outside, so its normal is -n
    forms = assemble_forms(space, sign=-1.0, follower=follower, spring=("end_bottom", 1e-4 * E * H))
    # shifts from half the long-tube ring limit downwards; the first that factorises by Cholesky
    shift = definite_shift(forms, [f * ring_limit(R, H, E, NU, 2, "sanders") for f in (0.5, 0.3, 0.1)])
    pcr, vecs = window(forms, shift, n_modes)
    pts = np.array([p.p for p in shell.mesh.ngmesh.Points()])
    nsc = space.fes.components[0].ndof // 3
    lobes = []
    for vec in vecs.T:
        disp = vertex_displacement(forms.full(vec), nsc, len(pts))
        ns, a, b, _ = ring_fourier(pts, disp, (0.0, 0.0), length / 2, 0.1 * length)
        lobes.append(int(ns[2:][np.argmax(np.hypot(a, b)[2:])]))
    return pcr, lobes, forms.ndof


# ---------------------------------------------------------------- post-processing (fast, no FE)
def _ring(n: int, phase_deg: float, centre=(0.0, 0.0), samples=200):
    th = np.linspace(0, 2 * np.pi, samples, endpoint=False)
    pts = np.stack([centre[0] + R * np.cos(th), centre[1] + R * np.sin(th), np.zeros_like(th)], 1)
    w = np.cos(n * (th - math.radians(phase_deg)))
    disp = np.stack([w * np.cos(th), w * np.sin(th), np.zeros_like(th)], 1)
    return pts, disp


@pytest.mark.parametrize("n, phase", [(2, 30.0), (3, 10.0), (4, 80.0)])
def test_ring_fourier_recovers_lobes_and_orientation(n, phase):
    pts, disp = _ring(n, phase)
    ns, a, b, rms = ring_fourier(pts, disp, (0.0, 0.0), 0.0, 1.0)
    amp = np.hypot(a, b)
    assert int(ns[np.argmax(amp)]) == n
    assert amp[n] == pytest.approx(1.0, abs=1e-9)
    assert (math.degrees(math.atan2(b[n], a[n])) / n) % (360 / n) == pytest.approx(phase, abs=1e-6)
    assert rms == pytest.approx(math.sqrt(0.5), rel=1e-9)


def _cells(orient):
    return [CellMode(i, j, n, 1.0, 0.25, o, (), (0.0, 0.0)) for (i, j), (n, o) in orient.items()]


def test_classify_patterns():
    checker = {(i, j): (2, 45.0 if (i + j) % 2 else 135.0) for i in range(2) for j in range(2)}
    assert classify(_cells(checker)) == "diamond"
    axial = {(i, j): (2, 0.0 if (i + j) % 2 else 90.0) for i in range(2) for j in range(2)}
    assert classify(_cells(axial)) == "alternating-ellipses"
    assert classify(_cells({(i, j): (3, 0.0) for i in range(2) for j in range(2)})) == "three-lobe"
    assert classify(_cells({(i, j): (4, 0.0) for i in range(2) for j in range(2)})) == "n-lobe"
    parallel = {(i, j): (2, 0.0) for i in range(2) for j in range(2)}
    assert classify(_cells(parallel)) == "mixed"


# ---------------------------------------------------------------- closed forms (slow)
@pytest.mark.slow
def test_long_tube_ring_buckling(report):
    """A long tube under follower pressure tends to the ring limit (n^2 - 1) D / R^3, n = 2."""
    pcr, lobes, ndof = tube_buckling(200.0, 3.0)
    ring = ring_limit(R, H, E, NU, 2, "sanders")
    report(
        f"long tube L/R = 20: FE {1e3 * pcr[0]:.4f} kPa vs ring 3D/R^3 {1e3 * ring:.4f} kPa "
        f"({100 * (pcr[0] / ring - 1):+.2f} %), n = {lobes[0]}, {ndof} dofs"
    )
    assert lobes[0] == 2
    assert pcr[0] == pytest.approx(ring, rel=0.03)


@pytest.mark.slow
def test_finite_tube_against_sanders_and_donnell(report):
    """L = 40: n = 2 and n = 3 (m = 1) against the analytical Sanders (follower) value; the dead-load
    run against Donnell's n^2-type closed form is looser (Donnell is shallow-shell)."""
    pcr, lobes, _ = tube_buckling(40.0, 2.0)
    s2, s3 = (float(mode_pressures(R, 40.0, H, 30.0, E, NU, n, 1, "sanders", axial=False)) for n in (2, 3))
    d2 = float(mode_pressures(R, 40.0, H, 30.0, E, NU, 2, 1, "donnell", axial=False))
    by_n = {}
    for p, n in zip(pcr, lobes, strict=True):
        by_n.setdefault(n, p)
    report(
        f"tube L = 40: FE n=2 {1e3 * by_n[2]:.4f} vs Sanders {1e3 * s2:.4f} kPa "
        f"({100 * (by_n[2] / s2 - 1):+.2f} %); n=3 {1e3 * by_n[3]:.4f} vs {1e3 * s3:.4f} kPa "
        f"({100 * (by_n[3] / s3 - 1):+.2f} %); Donnell n=2 {1e3 * d2:.4f}"
    )
    assert lobes[0] == 2
    assert by_n[2] == pytest.approx(s2, rel=0.03)
    assert by_n[3] == pytest.approx(s3, rel=0.03)


@pytest.mark.slow
def test_tube_mesh_convergence(report):
    """Refining the tube mesh moves pcr by less than 1 % and towards the closed form."""
    s2 = float(mode_pressures(R, 40.0, H, 30.0, E, NU, 2, 1, "sanders", axial=False))
    results = [(maxh, *tube_buckling(40.0, maxh, n_modes=2)) for maxh in (4.0, 2.0, 1.0)]
    errs = [abs(p[0] / s2 - 1) for _, p, _, _ in results]
    for (maxh, p, _, ndof), err in zip(results, errs, strict=True):
        report(
            f"tube convergence maxh {maxh}: {1e3 * p[0]:.5f} kPa, {ndof} dofs, |FE/Sanders - 1| = "
            f"{100 * err:.3f} %"
        )
    assert abs(results[2][1][0] / results[1][1][0] - 1) < 0.01
    assert errs[2] <= errs[0]


# ---------------------------------------------------------------- designs (slow)
@pytest.mark.slow
def test_gripper_thin_row_buckles_first(templates, report):
    design = load_design(templates / "gripper4x2.yaml")
    res, _ = analyse(design, fidelity="coarse", mesh_check="off")
    thin = sum(c.share_mode1 for c in res.cells if design.h[c.row][c.col] < 2.0)
    thick = sum(c.share_mode1 for c in res.cells if design.h[c.row][c.col] >= 2.0)
    report(
        f"gripper mode 1: {res.pcr_kpa:.3f} kPa, thin-row share {thin:.3f}, thick-row share "
        f"{thick:.4f}, cells taking part {[(c.row, c.col) for c in res.cells if c.participates_mode1]}"
    )
    assert thin > 0.95 and thick < 0.05
    assert all(design.h[c.row][c.col] < 2.0 for c in res.cells if c.participates_mode1)


@pytest.mark.slow
def test_uniform_design_buckles_over_the_array(report):
    """Equal cells buckle at nearly one pressure: every cell takes part in a mode within 3 % of
    mode 1 (the lowest modes form a near-degenerate cluster)."""
    design = design_from_dict({**SMALL, "name": "uniform3x3", "rows": 3, "cols": 3})
    res, _ = analyse(design, fidelity="coarse", mesh_check="off")
    part1 = sum(c.participates_mode1 for c in res.cells) / len(res.cells)
    report(
        f"uniform 3x3: mode 1 {res.pcr_kpa:.3f} kPa, {part1:.0%} of cells take part in mode 1; "
        f"per-cell first pcr {sorted(round(c.pcr_kpa, 3) for c in res.cells if c.pcr_kpa)}"
    )
    assert all(c.pcr_kpa is not None and c.pcr_kpa <= 1.03 * res.pcr_kpa for c in res.cells)


def _one_mode_per_cell(res, run) -> None:
    """Each cell's n, share and orientation are its reading in the mode that gives its pcr, that
    mode moves it, and no lower computed mode does."""
    for pos, c in enumerate(res.cells):
        assert c.pcr_kpa == pytest.approx(res.modes[c.mode - 1].pcr_kpa)
        reading = run.readings[c.mode - 1][pos]
        assert (reading.row, reading.col) == (c.row, c.col)
        assert (reading.n, reading.share, reading.orientation_deg) == (c.n, c.share, c.orientation_deg)
        assert reading in participating(run.readings[c.mode - 1])
        assert all(run.readings[k][pos] not in participating(run.readings[k]) for k in range(c.mode - 1))


@pytest.mark.slow
def test_gripper_every_cell_reached_at_coarse(templates, report):
    """The gripper's thick row lies above many modes of the thin row: its own spectral window
    reaches it, within 20 % of its analytical pcr; every cell's n is that of its pcr's mode."""
    design = load_design(templates / "gripper4x2.yaml")
    res, run = analyse(design, fidelity="coarse", mesh_check="off")
    thick = [c for c in res.cells if design.h[c.row][c.col] >= 2.0]
    report(
        f"gripper coarse: windows {[(round(w.shift_kpa, 3), w.modes) for w in res.windows]}; thick row "
        f"FE {[round(c.pcr_kpa, 3) for c in thick]} vs analytical {thick[0].analytical_kpa:.3f} kPa"
    )
    assert not res.unreached and all(c.pcr_kpa is not None for c in res.cells)
    assert all(abs(c.ratio - 1) < 0.20 for c in thick)
    _one_mode_per_cell(res, run)


@pytest.mark.slow
def test_checkerboard_of_three_thicknesses_every_cell_reached(report):
    """3 x 3, walls 1.5 / 2.0 / 2.5 mm in a Latin square (three groups, each spread over the
    array): every cell gets an FE pcr from one mode."""
    h = [[1.5, 2.0, 2.5], [2.0, 2.5, 1.5], [2.5, 1.5, 2.0]]
    design = design_from_dict({**SMALL, "name": "checker3x3", "rows": 3, "cols": 3, "h": h})
    res, run = analyse(design, fidelity="coarse", mesh_check="off")
    by_h: dict[float, list[float]] = {}
    for c in res.cells:
        by_h.setdefault(h[c.row][c.col], []).append(round(c.pcr_kpa, 3) if c.pcr_kpa else None)
    report(f"checkerboard 3x3: FE pcr by h {by_h}; {len(res.windows)} windows")
    assert not res.unreached
    _one_mode_per_cell(res, run)


@pytest.mark.slow
def test_unreachable_cell_fails_validate(tmp_path, templates):
    """A search limit below the thick row's pressure leaves it unreached: validate names the cells
    and exits 1; the JSON lists them and gives each a reason."""
    res = CliRunner().invoke(
        app,
        [
            "validate",
            str(templates / "gripper4x2.yaml"),
            "-o",
            str(tmp_path / "g"),
            "--fidelity",
            "coarse",
            "--max-pcr-kpa",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 1, res.output
    data = json.loads(res.stdout)
    assert sorted(map(tuple, data["unreached_cells"])) == [(1, j) for j in range(4)]
    thick = [c for c in data["cells"] if c["row"] == 1]
    assert all(c["pcr_kpa"] is None and "search limit" in c["unreached"] for c in thick)
    assert "FAILED: cell (1,0)" in res.stderr


# ---------------------------------------------------------------- the CLI (one real FE case in CI)
def test_validate_cli_end_to_end(tmp_path, report):
    """Real FE run at coarse fidelity on a 1 x 2 design: JSON on stdout, the files on disk."""
    design_file = tmp_path / "small.yaml"
    design_file.write_text(json.dumps(SMALL))
    out = tmp_path / "fe"
    res = CliRunner().invoke(
        app, ["validate", str(design_file), "-o", str(out), "--json", "--fidelity", "coarse"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["design"] == "small1x2" and data["model"] == "shell" and data["dofs"] > 1000
    assert data["load"] == "follower" and data["unreached_cells"] == []
    # one mode per row: each cell's pcr and n are those of the mode it names, and that mode moves it
    for c in data["cells"]:
        m = data["modes"][c["mode"] - 1]
        assert c["pcr_kpa"] == m["pcr_kpa"] and [c["row"], c["col"]] in m["cells"]
        assert all(
            data["modes"][k]["pcr_kpa"] >= c["pcr_kpa"]
            or [c["row"], c["col"]] not in data["modes"][k]["cells"]
            for k in range(len(data["modes"]))
        )
    # progress was reported as it happened, as plain timestamped lines (not a terminal)
    assert "assemble stiffness K0" in res.stderr and "spectral window 1" in res.stderr
    assert [(c["row"], c["col"]) for c in data["cells"]] == [(0, 0), (0, 1)]
    assert all(c["n"] == 2 for c in data["cells"])
    pcr = data["modes"][0]["pcr_kpa"]
    assert data["modes"] == sorted(data["modes"], key=lambda m: m["pcr_kpa"])
    # the two walled cells sit close to the analytical single-cell value (0.88 kPa)
    ana = data["cells"][0]["analytical_kpa"]
    assert 0.85 * ana < pcr < 1.15 * ana
    conv = data["convergence"]
    # the mesh check (auto): mode 1 at the next coarser level, within 2 %, so no finer mesh
    assert conv["evidence"] == "coarser" and [m["fidelity"] for m in conv["levels"]] == ["draft", "coarse"]
    assert conv["levels"][0]["dofs"] < data["dofs"] and conv["levels"][1]["pcr_kpa"] == pytest.approx(
        pcr, rel=1e-5
    )
    lo = conv["levels"][0]["pcr_kpa"]
    assert conv["change"] == pytest.approx((pcr - lo) / pcr, abs=2e-6) and abs(conv["change"]) < 0.02
    for name in ("fe_result.json", "fe_modes.vtu", "fe_mode1.png", "fe_convergence.png"):
        assert (out / name).stat().st_size > 0
    vtu = meshio.read(out / "fe_modes.vtu")
    assert len(vtu.cells_dict["triangle"]) > 100
    names = [k for k in vtu.point_data if k.startswith("mode_")]
    assert names == sorted(names) and names[0].startswith("mode_01_") and len(names) == len(data["modes"])
    for name in names:  # every mode scaled to max |u| = 1 (the vector's length)
        assert np.linalg.norm(vtu.point_data[name], axis=1).max() == pytest.approx(1.0, abs=1e-12)
    region_ids = set(np.unique(vtu.cell_data["region"][0]).tolist())
    named = {k: int(v[0]) for k, v in vtu.field_data.items() if not k.startswith("mode_")}
    assert {"cyl_0_0", "cyl_0_1"} <= set(named) and set(named.values()) == region_ids
    for k, mode in enumerate(data["modes"]):
        pcr_k = float(vtu.field_data[f"mode_{k + 1:02d}_pcr_kpa"][0])
        assert pcr_k == pytest.approx(mode["pcr_kpa"], rel=1e-4)  # the JSON is rounded
        assert int(vtu.field_data[f"mode_{k + 1:02d}_n"][0]) == mode["n"]
        assert f"mode_{k + 1:02d}_pattern_{mode['pattern']}" in vtu.field_data
    pvd = (out / "fe_modes.pvd").read_text()
    steps = re.findall(r'timestep="(\d+)" part="0" file="([^"]+)"', pvd)
    assert [int(t) for t, _ in steps] == list(range(1, len(data["modes"]) + 1))
    first = meshio.read(out / steps[0][1])
    assert np.linalg.norm(first.point_data["u"], axis=1).max() == pytest.approx(1.0, abs=1e-12)
    assert not list(out.glob(".*"))  # no temporary files left
    assert (out / "fe_result.json").stat().st_mode & 0o044  # readable by others, as usual files
    report(
        f"CI FE case: pcr {pcr:.3f} kPa (analytical {ana:.3f}), {data['dofs']} dofs, "
        f"{data['timings_s']['total']:.1f} s + mesh check {data['timings_s']['mesh_check_total']:.1f} s "
        f"({100 * conv['change']:+.2f} % from the {conv['levels'][0]['fidelity']} mesh)"
    )


def test_validate_rejects_bad_fidelity(tmp_path):
    design_file = tmp_path / "small.yaml"
    design_file.write_text(json.dumps(SMALL))
    res = CliRunner().invoke(
        app, ["validate", str(design_file), "-o", str(tmp_path / "x"), "--fidelity", "ultra"]
    )
    assert res.exit_code == 2
    assert "fidelity" in res.output and "coarse" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "x").exists()


def test_validate_rejects_bad_mesh_check(tmp_path):
    design_file = tmp_path / "small.yaml"
    design_file.write_text(json.dumps(SMALL))
    res = CliRunner().invoke(
        app, ["validate", str(design_file), "-o", str(tmp_path / "x"), "--mesh-check", "up"]
    )
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "--mesh-check = 'up'" in res.output and "auto, finer, both, off" in res.output
    assert not (tmp_path / "x").exists()


# ---------------------------------------------------------------- free walls (how the body is held)
def test_free_walls_support_carries_no_force():
    """The 3-2-1 support of a free body only removes rigid motions: the cavity pressure on the
    closed mid-surface is self-equilibrated, so the reactions of the pre-buckling state vanish."""
    import scipy.sparse as sps

    from sponge_fab.solve.model import _pin_3_2_1, build_model
    from sponge_fab.solve.shell import _csr, pressure_load

    run = build_model(design_from_dict(SMALL), "coarse", walls="free")
    space = run.forms.space
    fixed = _pin_3_2_1(space)
    bend, memb = stiffness(space)
    n = memb.shape[0]
    k = _csr(bend.mat)
    k = k + sps.block_diag([memb, sps.csr_matrix((k.shape[0] - n, k.shape[0] - n))]).tocsr()
    f = pressure_load(space).vec.FV().NumPy().copy()
    u0 = run.forms.prebuckling.vec.FV().NumPy()
    reactions = (k @ u0 - f)[fixed]
    assert len(set(fixed)) == 6 and np.abs(reactions).max() < 1e-12 * np.abs(f).sum()
    assert np.abs(u0).max() > 0  # a real deformation, not a singular solve


def test_free_walls_buckle_below_clamped_walls():
    design = design_from_dict(SMALL)
    clamped, _ = analyse(design, fidelity="coarse", mesh_check="off")
    free, _ = analyse(design, fidelity="coarse", mesh_check="off", walls="free")
    assert clamped.supports == "side walls fixed" and free.supports == "side walls free (3-2-1 support)"
    assert not free.unreached and free.dofs > clamped.dofs  # the walls' dofs are free now
    assert 0.6 * clamped.pcr_kpa < free.pcr_kpa < clamped.pcr_kpa


@pytest.mark.parametrize(
    "args, message",
    [
        (["--walls", "loose"], "--walls = 'loose': must be one of clamped, free"),
        (["--walls", "free", "--periodic"], "the periodic supercell has no walls"),
        (["--walls", "free", "--model", "solid"], "the solid model clamps them"),
    ],
)
def test_validate_rejects_bad_walls(tmp_path, args, message):
    design_file = tmp_path / "small.yaml"
    design_file.write_text(json.dumps(SMALL))
    res = CliRunner().invoke(app, ["validate", str(design_file), "-o", str(tmp_path / "x"), *args])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert message in " ".join(res.output.split()), res.output
    assert not (tmp_path / "x").exists()


# ---------------------------------------------------------------- the mesh check
def test_convergence_pair_and_change():
    chosen, lo, hi = (
        MeshLevel("default", 0.86, 26000),
        MeshLevel("coarse", 0.85, 16000),
        MeshLevel("fine", 0.87, 58000),
    )
    down = Convergence(chosen, coarser=lo)
    assert down.evidence == "coarser" and down.pair == (lo, chosen) and down.levels == (lo, chosen)
    assert down.change == pytest.approx((0.86 - 0.85) / 0.86)
    both = Convergence(chosen, coarser=lo, finer=hi)
    assert both.evidence == "finer" and both.levels == (lo, chosen, hi)
    assert both.change == pytest.approx((0.87 - 0.86) / 0.87)
    assert "coarse, 16000 dofs" in down.summary() and "+1.16 %" in down.summary()
    with pytest.raises(ValueError, match="no level"):
        Convergence(chosen)


def test_mesh_check_rules(monkeypatch):
    """auto: the next coarser level, and the finer one too only when the change exceeds the limit;
    finer / both / off as asked. Every level is a real solve of mode 1 on its own mesh."""
    import importlib

    analyse_mod = importlib.import_module("sponge_fab.solve.analyse")  # the package exports the function

    design = design_from_dict(SMALL)
    auto, _ = analyse(design, fidelity="coarse")
    c = auto.convergence
    assert c is not None and c.evidence == "coarser" and [m.fidelity for m in c.levels] == ["draft", "coarse"]
    assert abs(c.change) <= analyse_mod.ACCEPT_CHANGE and "no finer mesh" in c.rule
    assert c.coarser is not None and c.coarser.dofs < auto.dofs and c.chosen.pcr_kpa == auto.modes[0].pcr_kpa
    finer, _ = analyse(design, fidelity="coarse", mesh_check="finer")
    f = finer.convergence
    assert f is not None and [m.fidelity for m in f.levels] == ["coarse", "default"] and f.evidence == "finer"
    assert f.finer is not None and f.finer.dofs > auto.dofs
    # the coarser level's pcr is the same in both runs (same mesh, same solve)
    monkeypatch.setattr(analyse_mod, "ACCEPT_CHANGE", 0.1 * abs(c.change))
    wide, _ = analyse(design, fidelity="coarse")
    w = wide.convergence
    assert w is not None and [m.fidelity for m in w.levels] == ["draft", "coarse", "default"]
    assert w.evidence == "finer" and "exceeds" in w.rule
    assert w.coarser == c.coarser and w.finer == f.finer
    off, _ = analyse(design, fidelity="coarse", mesh_check="off")
    assert off.convergence is None
    # a coarser mesh whose mode 1 lies below every trial shift: the finer mesh gives the evidence
    # (a shift just above the chosen mesh's mode 1 lies above draft's and below default's)
    monkeypatch.setattr(analyse_mod, "CHECK_SHIFTS", (1.002,))
    fallback, _ = analyse(design, fidelity="coarse")
    fb = fallback.convergence
    assert fb is not None and fb.coarser is None and fb.finer is not None and "far from converged" in fb.rule
    assert fb.finer.dofs == f.finer.dofs and fb.finer.pcr_kpa == pytest.approx(f.finer.pcr_kpa, rel=1e-5)
    # and a finer one too: the analysis stops with a one-line reason
    monkeypatch.setattr(analyse_mod, "CHECK_SHIFTS", (5.0,))
    with pytest.raises(StageError, match="far from converged: choose a finer --fidelity"):
        analyse(design, fidelity="coarse")


@pytest.mark.slow
def test_mesh_check_bound_holds_on_a_ladder(report):
    """The auto mesh check's claim: the change from the next coarser level bounds the chosen
    mesh's error. Measured on the 1 x 2 design from draft to extra-fine: the error of coarse and
    default against the Richardson extrapolation of the three finest levels is below that change
    (docs/fe.md has the templates' ladders)."""
    from sponge_fab.solve.analyse import FIRST_SHIFTS
    from sponge_fab.solve.model import build_model
    from sponge_fab.solve.output import observed_rate

    design = design_from_dict(SMALL)
    ladder = {}
    for level in ("draft", "coarse", "default", "fine", "extra-fine"):
        run = build_model(design, level, False, True)
        run.first_window([f * 0.878e-3 for f in FIRST_SHIFTS], 1)
        ladder[level] = (run.ndof, 1000.0 * float(run.pcr_mpa[0]))
    levels = list(ladder.values())
    p = observed_rate(levels)
    assert p is not None and 2.5 < p < 5.5  # order-2 elements: eigenvalue error ~ h^4
    (_, _), (n1, p1), (n2, p2) = levels[-3:]
    h1, h2 = n1**-0.5, n2**-0.5
    exact = p2 + (p2 - p1) * h2**p / (h1**p - h2**p)
    lines = []
    for chosen, coarser in (("coarse", "draft"), ("default", "coarse")):
        err = abs(exact - ladder[chosen][1]) / exact
        change = abs(ladder[chosen][1] - ladder[coarser][1]) / ladder[chosen][1]
        assert err < change, (chosen, err, change)
        lines.append(f"{chosen}: error {100 * err:.2f} % < change from {coarser} {100 * change:.2f} %")
    report(f"mesh check bound, 1 x 2 L36: order {p:.2f}, extrapolated {exact:.4f} kPa; " + "; ".join(lines))


# ---------------------------------------------------------------- the published samples (slow)
@pytest.mark.slow
@pytest.mark.parametrize("sample_id", ["L46", "L36", "L25"])
def test_published_sample(sample_id, published, templates, report):
    """Full 4 x 4, side walls fixed: pcr within 15 % of the published FE and measured values and
    the published lobe count; the pattern of the first buckling group is reported beside the
    published label together with the competing modes (the labels form after buckling). Every cell
    is reached, the inner ones too (at L25 they buckle 11 % above mode 1, above a 16-mode cluster of
    the edge cells: the windows above the first tile the spectrum until they are moved)."""
    s = next(x for x in published["samples"] if x["id"] == sample_id)
    res, run = analyse(load_design(templates / s["template"]), fidelity="default", mesh_check="off")
    assert not res.unreached, [(c.row, c.col, c.unreached) for c in res.unreached]
    inner = [c for c in res.cells if 0 < c.row < 3 and 0 < c.col < 3]
    report(
        f"{sample_id} inner cells: "
        + ", ".join(f"({c.row},{c.col}) mode {c.mode} {c.pcr_kpa:.3f} kPa" for c in inner)
    )
    m1 = res.modes[0]
    by_n = {}
    for m in res.modes:
        by_n.setdefault(m.n, m)
    report(
        f"{sample_id}: FE {m1.pcr_kpa:.3f} kPa (published FE {s['pcr_fe']}, measured "
        f"{s['pcr_experiment']}; {100 * (m1.pcr_kpa / s['pcr_fe'] - 1):+.1f} % / "
        f"{100 * (m1.pcr_kpa / s['pcr_experiment'] - 1):+.1f} %), n = {m1.n} (published {s['n']}), "
        f"mode-1 pattern {m1.pattern}, group of {res.group_modes} modes: {res.array_pattern} "
        f"(published {s['pattern']}); lowest per n: "
        + ", ".join(f"n={n} {m.pcr_kpa:.3f} {m.pattern}" for n, m in sorted(by_n.items()))
        + f"; {res.dofs} dofs, {res.timings_s['total']:.0f} s"
    )
    assert m1.pcr_kpa == pytest.approx(s["pcr_fe"], rel=0.15)
    assert m1.pcr_kpa == pytest.approx(s["pcr_experiment"], rel=0.15)
    assert m1.n == s["n"]
    if sample_id == "L25":
        # Measured mismatch, kept as evidence: the lowest group (8 modes within 0.2 %) moves only
        # the four corner cells (next to two clamped walls), the edge cells follow at +4 %; every
        # cell that moves in the computed modes has three lobes, as the published label says.
        assert res.array_pattern == "localized"
        assert all(c.n == 3 for reading in run.readings for c in participating(reading))
        group = {(c.row, c.col) for r in run.readings[: res.group_modes] for c in participating(r)}
        assert group == {(0, 0), (0, 3), (3, 0), (3, 3)}
    else:
        assert res.array_pattern == s["pattern"]


def test_shift_above_a_buckling_pressure_is_caught(report):
    """The shift-invert window only sees pressures near its shift, so the first window's shift
    must lie below mode 1. K0 + sA factorises by Cholesky exactly when no buckling pressure lies at
    or below s: just below mode 1 it must factorise, just above it must not, and the shift chain
    must step past the shifts above mode 1 to one below it, where the window returns the same
    mode 1 as a shift far below it."""
    from sponge_fab.solve.model import build_model

    design = design_from_dict(SMALL)
    run = build_model(design, "coarse")
    low = definite_shift(run.forms, [0.4e-3])
    good = window(run.forms, low, 2)[0][0]
    run.forms.cholesky(0.999 * good)  # just below mode 1: positive definite
    with pytest.raises(NotDefinite):
        run.forms.cholesky(1.001 * good)  # just above it: not
    moved = definite_shift(run.forms, [1.5 * good, 1.2 * good, 0.9 * good])
    again = window(run.forms, moved, 2)[0][0]
    report(
        f"shift check: mode 1 {1000 * good:.4f} kPa; Cholesky of K0 + sA succeeds at 0.999 x and "
        f"fails at 1.001 x mode 1; the chain 1.5x, 1.2x, 0.9x stopped at {1000 * moved:.4f} kPa, "
        f"mode 1 there {1000 * again:.4f} kPa"
    )
    assert moved == pytest.approx(0.9 * good) and again == pytest.approx(good, rel=1e-6)


def test_refactorised_pencil_solves_like_a_fresh_factorisation():
    """The pencil's one CHOLMOD factor (one ordering per mesh, refactorised in place for every
    shift, also after a failed one) solves K0 + sA exactly as a factorisation of its own does."""
    from sponge_fab.solve.buckling import Cholesky
    from sponge_fab.solve.model import build_model

    run = build_model(design_from_dict(SMALL), "coarse")
    with pytest.raises(NotDefinite):
        run.forms.cholesky(2.0e-3)  # above mode 1 (0.88 kPa): fails
    shared = run.forms.pencil._symbolic
    assert shared is not None
    fac = run.forms.cholesky(0.5e-3)
    assert fac.factor is shared  # the one symbolic analysis, refactorised after the failed shift
    rhs = np.random.default_rng(1).standard_normal(run.forms.ndof)
    full = run.forms.matrix(0.5e-3)
    fresh = Cholesky(full, 0.5e-3)
    assert fresh.factor is not shared
    x, y = fac.solve(rhs), fresh.solve(rhs)
    assert np.linalg.norm(x - y) < 1e-10 * np.linalg.norm(y)
    assert np.linalg.norm(full @ x - rhs) < 1e-8 * np.linalg.norm(rhs)
    # the operators from the lower triangles are the full symmetric products
    v = np.random.default_rng(2).standard_normal(run.forms.ndof)
    assert np.allclose(run.forms.K @ v + 0.5e-3 * (run.forms.A @ v), full @ v, rtol=1e-12, atol=0)


def _monolithic_k0(space) -> ngs.BilinearForm:
    """K0 as one condensed form with the Regge interpolation inside the membrane integrand (as it
    was assembled before the split): the reference for :func:`stiffness`."""
    mesh, E, nu, h = space.shell.mesh, space.E, space.nu, space.h
    nv, cnv, P = _frame(mesh)
    (u, m, al), (v, dm, dal) = space.fes.TnT()
    m, al, dm, dal = m.Trace(), al.Trace(), dm.Trace(), dal.Trace()
    regge = ngs.HCurlCurl(mesh, order=space.shell.order - 1, discontinuous=True)
    gu, gv = ngs.Grad(u).Trace(), ngs.Grad(v).Trace()
    eu, ev = ngs.Interpolate(ngs.Sym(P * gu), regge), ngs.Interpolate(ngs.Sym(P * gv), regge)
    hu = (u.Operator("hesseboundary").trans * nv).Reshape((3, 3))
    hv = (v.Operator("hesseboundary").trans * nv).Reshape((3, 3))
    cm = (1 + nu) / E * (m - nu / (1 + nu) * ngs.Trace(m) * P)
    a = ngs.BilinearForm(space.fes, symmetric=True, condense=True)
    a += h * ngs.InnerProduct(_stress(eu, P, E, nu), ev) * ngs.ds
    a += -12 / h**3 * ngs.InnerProduct(cm, dm) * ngs.ds
    a += (ngs.InnerProduct(dm, hu) + ngs.InnerProduct(m, hv)) * ngs.ds
    edge = -m[cnv, cnv] * (gv[nv, cnv] - dal * cnv) - dm[cnv, cnv] * (gu[nv, cnv] - al * cnv)
    a += edge * ngs.ds(element_boundary=True)
    a.Assemble()
    return a


@pytest.mark.parametrize(
    ("case", "order"), [("periodic L36 cell", 2), ("walled 1 x 2", 2), ("walled 1 x 2", 3)]
)
def test_split_stiffness_is_the_monolithic_form(templates, report, case, order):
    """K0 assembled in parts (bending condensed, the membrane as B^T D B added after the
    condensation) is the condensed whole form on the free dofs, to rounding: on the periodic cell
    and on a walled design with clamped side walls, at the shell's order and one above."""
    periodic = case.startswith("periodic")
    design = load_design(templates / "paper_L36.yaml") if periodic else design_from_dict(SMALL)
    surface = cavity_surface(design, periodic)
    shell = mesh_surface(surface, maxh_for(surface, design.R, "coarse"), order)
    mat = design.material
    space = shell_space(shell, mat.E_mpa, mat.nu, clamped=None if periodic else "wall_.*", periodic=periodic)
    idx = np.flatnonzero(np.array([space.free[i] for i in range(len(space.free))], dtype=bool))
    n = space.fes.ndof
    with ngs.TaskManager():
        ref = free_block(_monolithic_k0(space).mat, idx, n)
        bending, membrane = stiffness(space)
        split = free_block(bending.mat, idx, n) + free_block(membrane, idx, n)
    diff = sp.linalg.norm(split - ref) / sp.linalg.norm(ref)
    report(f"K0 split vs monolithic, {case}, order {order}, {len(idx)} free dofs: rel. Frobenius {diff:.1e}")
    assert diff < 1e-10


def test_definite_window_equals_the_buckling_mode_window():
    """At a proven shift the window is solved as the standard problem L^-1 P K0 P' L^-T; the same
    shift through ARPACK's buckling mode with an LDL^T factor gives the same pressures and modes."""
    from sponge_fab.solve.buckling import Factor
    from sponge_fab.solve.model import build_model

    run = build_model(design_from_dict(SMALL), "coarse")
    shift = definite_shift(run.forms, [0.7e-3])
    p_std, v_std = window(run.forms, shift, 6)
    run.forms._factors[shift] = Factor(run.forms, shift)  # the indefinite windows' path
    p_buck, v_buck = window(run.forms, shift, 6)
    assert p_std == pytest.approx(p_buck, rel=1e-8)
    K = run.forms.matrix(0.0)
    for j in range(3):  # the lowest three are distinct: their vectors must be parallel
        a, b = v_std[:, j], v_buck[:, j]
        assert abs(a @ (K @ b)) / np.sqrt((a @ (K @ a)) * (b @ (K @ b))) > 1 - 1e-8


def test_vertex_modes_are_scaled_by_the_longest_displacement_vector():
    """The mode picture draws the largest displacement as a quarter of R: the vertex modes are
    scaled by the longest displacement vector, not by the largest single component."""
    from sponge_fab.solve.model import build_model

    run = build_model(design_from_dict(SMALL), "coarse")
    run.first_window([0.8e-3, 0.5e-3], 2)
    disp = run.vertex_modes(0)
    assert np.linalg.norm(disp, axis=1).max() == pytest.approx(1.0, abs=1e-12)
    assert np.abs(disp).max() < 1.0 - 1e-6  # a real 3-D mode: no single component carries it all


@pytest.mark.parametrize(
    ("name", "model", "periodic"),
    [
        ("paper_L36", "shell", False),
        ("fluidic2x1", "shell", False),
        ("gripper4x2", "shell", True),
        ("paper_L25", "solid", True),
    ],
)
def test_the_size_estimate_follows_the_real_meshes(name, model, periodic, templates, report):
    """The size bound's estimate (mesh/budget.py, no mesher) against the real mesh's unknowns at
    coarse: within 15 % on the templates it was fitted to (validate/size_estimate.py gives all
    of them), so a refusal on the estimate is a refusal of the real model."""
    from sponge_fab.mesh.budget import estimate_unknowns, mesh_unknowns

    design = load_design(templates / f"{name}.yaml")
    est, real = (
        estimate_unknowns(design, model, "coarse", periodic),
        mesh_unknowns(design, model, "coarse", periodic),
    )
    report(
        f"size estimate, {name} {model} coarse{' periodic' if periodic else ''}: "
        f"{est} / {real} = {est / real:.3f}"
    )
    assert 0.85 < est / real < 1.15


@pytest.mark.slow  # one coarse FE analysis of the gripper, about 25 s
def test_every_cell_of_the_gripper_at_l46_gets_an_fe_pcr(templates, report):
    """Issue 39 (5): at L = 46 mm the windows stopped at 3.609 kPa (1.47 x the thick row's
    analytical 2.452 kPa) and left the corner cells (1,0) and (1,3), held by the clamped side
    walls, without an FE pcr. The windows now tile on upwards until every cell is moved (up to
    2 x the group's analytical pcr): the corners buckle at about 3.68 kPa with three lobes."""
    from sponge_fab.solve import analyse

    design = load_design(templates / "gripper4x2.yaml").replace(L=46)
    result, _ = analyse(design, fidelity="coarse", mesh_check="off")
    corners = {(c.row, c.col): c for c in result.cells if c.row == 1 and c.col in (0, 3)}
    report(
        "gripper L = 46 coarse: corner cells "
        + ", ".join(f"({r},{c}) {x.pcr_kpa:.3f} kPa n = {x.n}" for (r, c), x in corners.items())
    )
    assert not result.unreached
    assert all(3.4 < x.pcr_kpa < 4.0 and x.n == 3 for x in corners.values())
