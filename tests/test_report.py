"""Report pieces without a browser: depth-buffered renders, the exploded layout, the convergence
plot's observed rate, plain-language warnings and picture sizes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sponge_fab.design import load_design
from sponge_fab.geometry.render import Shape, render
from sponge_fab.report.advice import RULES, advise
from sponge_fab.report.figures import exploded_layout
from sponge_fab.report.html import png_size
from sponge_fab.solve.advice import fe_warnings
from sponge_fab.solve.analyse import _notes
from sponge_fab.solve.output import observed_rate, plot_convergence
from sponge_fab.solve.result import FECell, FEMode, FEResult


def test_flat_faces_render_flat():
    """A box as a soup of many small triangles: with a depth buffer each visible face is one
    uniform shade (matplotlib's per-triangle depth sort streaks such faces)."""
    box = trimesh.creation.box((40, 30, 20)).subdivide().subdivide().subdivide()
    image, project = render([Shape(box, (0.8, 0.5, 0.2))], elev=30, azim=-60, size=(600, 500))
    top = project(np.array([[0.0, 0.0, 10.0]]))[0].round().astype(int)
    patch = image[top[1] - 15 : top[1] + 15, top[0] - 15 : top[0] + 15].astype(float)
    assert patch.std(axis=(0, 1)).max() < 1.5  # one flat shade, no streaks
    assert (image < 250).any(axis=2).mean() > 0.2  # the box fills the picture


def test_exploded_parts_are_apart_and_moved_along_their_pull(templates):
    from sponge_fab.casting import build_molds
    from sponge_fab.geometry.mesh import to_trimesh

    molds = build_molds(load_design(templates / "gripper4x2.yaml"))
    parts = [(p.name, p.pour, p.pull, to_trimesh(p.solid)) for p in molds.parts]
    laid = exploded_layout(parts)
    assert [n for n, _ in laid] == [p[0] for p in parts]
    boxes = [m.bounds for _, m in laid]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            apart = (boxes[i][1] < boxes[j][0]) | (boxes[j][1] < boxes[i][0])
            assert apart.any(), (laid[i][0], laid[j][0])
    for (name, _, pull, mesh), (_, moved) in zip(parts, laid, strict=True):
        shift = moved.bounds[0] - mesh.bounds[0]
        along = shift - np.array([0.0, shift[1], 0.0]) if abs(pull[1]) < 0.5 else shift
        # apart from the sideways placement of a pour's set (+y), a part moves only along its pull
        assert np.linalg.norm(np.cross(along, pull)) < 1e-6 * max(np.linalg.norm(along), 1), name


def test_observed_rate_of_a_known_sequence():
    levels = [(n, 0.9 + 4.0 / n) for n in (2_000, 8_000, 20_000)]  # error ~ h^2, h ~ n^-1/2
    assert observed_rate(levels) == pytest.approx(2.0, abs=1e-6)
    assert observed_rate(levels[:2]) is None
    assert observed_rate([(1_000, 1.0), (4_000, 0.9), (16_000, 0.95)]) is None  # oscillates


def test_convergence_plot_says_whether_a_rate_was_observed(tmp_path):
    two = [(10_000, 0.925), (40_000, 0.922)]
    assert plot_convergence(two, tmp_path / "two.png", "two meshes") is None
    three = [(n, 0.92 + 30.0 / n) for n in (10_000, 40_000, 160_000)]
    assert plot_convergence(three, tmp_path / "three.png", "three meshes") == pytest.approx(2.0, abs=1e-6)
    assert png_size((tmp_path / "three.png").read_bytes())[2] == pytest.approx(150, abs=0.5)
    with pytest.raises(ValueError, match="1 mesh levels given"):
        plot_convergence(two[:1], tmp_path / "one.png", "one mesh")


def test_every_stage_warning_gets_plain_advice(templates):
    """The stages' own sentences (FE notes, window and wall warnings) each match a rule, so none
    reaches the reader as bare jargon."""
    modes = (
        FEMode(0.922, "localized", 3, ((0, 0),)),
        FEMode(0.923, "localized", 3, ((0, 3),)),
        FEMode(1.007, "alternating-ellipses", 2, tuple((r, c) for r in range(2) for c in range(4))),
    )
    texts = list(_notes(modes, 8))
    texts += [
        "window 1-2 is too narrow for selective actuation: 1.00-1.10 kPa after the +-15.0 % "
        "model margin (needs upper >= 1.1 x lower)",
        "cell (0,1): FE and analytical pcr differ by more than 15 % (FE 0.700 kPa vs 0.927 kPa); "
        "believe the FE value",
        "3 cell walls are thinner than the fdm-0.4 process's minimum of 1.2 mm: [(0, 0)]",
        "h/R = 0.30 exceeds 0.25: thin-shell predictions are less reliable (trust the FE result)",
        # the nonlinear stage's (sponge_fab.build._nonlinear; the slow build --nonlinear test
        # checks that the warnings of a real run match these rules too)
        "nonlinear: no pcr read: the path ends before buckling, at p = 3.412 kPa (analytical pcr "
        "2.950 kPa): run sponge-fab inflate --to-volume ML for a longer path",
        "nonlinear: the pores of cells (0,1), (0,2) do not reach their objects on the path; their "
        "grasp pressures are not predicted",
        "nonlinear: the grasp windows keep their data: actuation: cell (1,0) has no grasp",
        "grasp windows use predicted contact onsets (nonlinear FE) where no measured grasp is "
        "given: an onset is where the pore reaches the object, not a holding force",
        "nonlinear: pattern read at the last state of the volume-controlled path (dV = 812.0 "
        "mm^3): the path ends before 1.2 x the volume change at pcr",
        "nonlinear: pattern read at the last state of the volume-controlled path (state 9, dV = "
        "812.0 mm^3; the 4 states after it lie on branches the experiment jumps over): the path "
        "ends before 1.2 x the volume change at pcr",
    ]
    # the inflation's snap-back notes, as inflate.read_snaps writes them
    from sponge_fab.solve.inflate import InflationResult, PathPoint, read_snaps

    paths = [
        [PathPoint(v, 1e-3 * v, 1, 1, 1.0) for v in dv]
        for dv in ([0.0, 1.0, 2.0, 1.5, 2.5], [0.0, 1.0, 2.0, 1.5])
    ]
    # a computed jump at the turn's volume
    paths.append(
        paths[1][:3] + [PathPoint(1.9, 1.9e-3, 1, 1, 1.0), PathPoint(2.0, 1.5e-3, 0, 0, 0.0, jumped=True)]
    )
    for points in paths:
        result = InflationResult("g", "side walls fixed", "coarse", 1, 1.0, 1.0, {}, points=points)
        read_snaps(result)
        texts += [f"nonlinear: {n}" for n in result.notes]
    # a jump that failed (inflate.trace_path's note)
    texts.append(
        "nonlinear: the jump at fixed volume after dV = 46838.7 mm^3 (2.9955 kPa) failed (Newton did "
        "not converge 262 mm (coefficient norm) past the turn); the path goes on along the unstable "
        "branches"
    )
    # the FE stage's own advice (solve.advice), from a result with every kind of disagreement
    cells = (
        FECell(0, 0, 0.70, 1, 3, 0.5, 0.0, 0.927, 2, 0.755, True, 3, 0.5, True),  # lobes and pcr
        FECell(0, 1, None, None, None, None, None, 3.39, 2, None, False, 2, 0.0, False, "no mode"),
    )
    fe = FEResult("g", "shell", "side walls fixed", "coarse", 100, modes, cells, {"total": 1.0})
    fe_texts = fe_warnings(fe)
    assert len(fe_texts) == 3  # lobe count, pressure ratio, unreached
    # one flagged ratio reads as one number, a range of them as a range
    assert "pressure is -24 % from the analytical one" in fe_texts[1]
    two = FECell(1, 0, 0.60, 1, 3, 0.5, 0.0, 0.927, 2, 0.647, True, 3, 0.5, True)
    wide = fe_warnings(FEResult("g", "shell", "side walls fixed", "coarse", 100, modes, (cells[0], two), {}))
    assert any("pressure is -35 to -24 % from the analytical one" in t for t in wide)
    texts += fe_texts
    assert len(texts) == 20
    for text in texts:
        a = advise(text)
        assert any(p.search(text) for p, _ in RULES), text
        assert a.detail == text and a.why and a.todo and "Read the technical detail" not in a.todo
    assert (
        advise("window 1-2 is too narrow for selective actuation: x").title
        == "Groups 1 and 2 may buckle together"
    )
    odd = advise("something new: 3 things")
    assert odd.title == "Something new" and odd.detail == "something new: 3 things"


def test_a_group_designed_to_buckle_together_is_not_told_to_differ():
    """Issue 39 (2): the gripper's four identical row-0 cells (h 1.5 mm) buckle within 2 % of
    each other, as designed, yet got "make the wall thicknesses of the groups differ more". Near
    modes that move cells of one wall thickness are a note that says so; near modes of cells with
    different walls keep the warning."""
    row0 = {(0, j): 1.5 for j in range(4)} | {(1, j): 2.5 for j in range(4)}
    together = tuple(FEMode(0.922 + 0.002 * j, "localized", 2, ((0, j),)) for j in range(4))
    (note, *_) = _notes(together, 8, row0)
    a = advise(note)
    assert "of one wall thickness (h = 1.5 mm), which are designed to buckle together" in note
    assert a.level == "note" and "as designed" in a.title and "differ more" not in a.todo
    mixed = (FEMode(0.922, "localized", 2, ((0, 0),)), FEMode(0.925, "localized", 2, ((1, 0),)))
    (note, *_) = _notes(mixed, 8, row0)
    a = advise(note)
    assert a.level == "warning" and "differ more" in a.todo


def test_nonlinear_section_tells_a_computed_jump_from_one_read_off_the_path(templates):
    """A path with two snap-backs, one the path came back past by itself and one it jumped at
    fixed volume: the report's nonlinear section names each jump's volume and pressures and how
    it was found, in path order."""
    from sponge_fab.report.html import ReportData, _nonlinear
    from sponge_fab.solve.inflate import InflationResult, PathPoint, read_snaps

    def pt(dv_ml: float, p_kpa: float, jumped: bool = False) -> PathPoint:
        return PathPoint(1000.0 * dv_ml, p_kpa / 1000.0, 3, 1, 1.0, jumped=jumped)

    points = [pt(0.0, 0.0), pt(5.0, 0.6), pt(10.1, 0.9096), pt(9.9, 0.905)]
    points += [pt(10.1, 0.9011, jumped=True), pt(20.0, 1.6), pt(30.0, 2.4), pt(29.0, 2.3)]
    points += [pt(29.8, 2.2), pt(30.5, 2.25)]
    result = InflationResult("g", "side walls fixed", "coarse", 1000, 1.0, 1.0, {}, points=points)
    read_snaps(result)
    assert [sn.computed for sn in result.snaps] == [True, False]
    design = load_design(templates / "gripper4x2.yaml")
    html = _nonlinear(ReportData(design, "0" * 64, [], nonlinear=result))
    first = "at 10.100 ml from 0.910 to 0.901 kPa, computed at fixed volume"
    # the path returns to 30 ml between 29.8 ml (2.2 kPa) and 30.5 ml (2.25 kPa)
    second = "at 30.000 ml from 2.400 to 2.214 kPa, read where the path returns"
    assert "Snap-backs: the volume turns back" in html
    assert first in html and second in html and html.index(first) < html.index(second)
    assert "(9 steps)" in html


@pytest.mark.parametrize("name", ["gripper4x2", "paper_L36", "fluidic2x1"])
def test_cell_map_labels_are_readable_at_the_size_shown(name, templates, tmp_path, monkeypatch):
    """Issue 39 (10): the cell map's labels were about 6 px tall as the report shows them (5 pt
    at 150 dpi, shown at 96 px per inch). Now at least 7.5 pt (10 CSS px), with a short label
    where the full one does not fit the pore."""
    import matplotlib.axes

    from sponge_fab.analytical import predict
    from sponge_fab.design import load_design
    from sponge_fab.report import figures

    sizes: list[float] = []
    real = matplotlib.axes.Axes.text

    def text(self, x, y, s, *args, **kwargs):
        if "fontsize" in kwargs and "kPa" in s:
            sizes.append(kwargs["fontsize"])
        return real(self, x, y, s, *args, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "text", text)
    design = load_design(templates / f"{name}.yaml")
    cells = predict(design)
    figures.lattice_map(
        design,
        {(c.row, c.col): c.pcr_kpa for c in cells},
        {(c.row, c.col): c.buckling.n for c in cells},
        tmp_path / "map.png",
        name,
    )
    assert len(sizes) == len(cells) and min(sizes) * 96 / 72 >= 10.0


def test_the_3d_views_keep_the_y_and_z_ticks_apart():
    """Issue 39 (10): in the 3-D views the y and z ticks piled onto one line at the left edge
    (looked at in Chromium at 800 px): seen from the old eye the y axis stood 47 deg from the z
    axis on screen. From the new eye it is 65 deg, and every axis has at most 5 small ticks."""
    import re

    from sponge_fab.report.interactive import SCRIPT

    eye = re.search(r"eye: \{x: ([-\d.]+), y: ([-\d.]+), z: ([-\d.]+)\}", SCRIPT)
    view = -np.array([float(v) for v in eye.groups()])
    view /= np.linalg.norm(view)

    def on_screen(axis):
        a = np.array(axis, dtype=float)
        p = a - a.dot(view) * view
        return p / np.linalg.norm(p)

    angle = np.degrees(np.arccos(abs(on_screen((0, 1, 0)).dot(on_screen((0, 0, 1))))))
    assert angle > 60, angle
    assert "nticks: 5" in SCRIPT and "tickfont: {size: 10}" in SCRIPT


def test_a_heading_is_never_left_alone_at_the_foot_of_a_printed_page():
    """Issue 39 (10): the PDF left "Casting plan" alone at the foot of a page; Chromium does not
    keep a heading with the next block by ``break-after: avoid`` when that block is too tall to
    follow it. Each heading now carries (for print) 8 lines of room it cannot be split from, and
    the casting plan's heading, first line and picture are one block (the printed PDF, rendered
    and looked at: the section now starts its page with its picture)."""
    from sponge_fab.report.html import CSS

    print_rules = CSS[CSS.index("@media print") :]
    assert "h2,h3,.keep{break-inside:avoid}" in print_rules
    assert 'h2::after,h3::after{content:"";display:block;height:8em;margin-bottom:-8em}' in print_rules


def test_the_casting_plan_heading_travels_with_its_picture(tmp_path):
    from sponge_fab.report.html import _casting

    data = type("D", (), {})()
    data.casting = {"parts": [], "pours": [], "steps": [], "profile": "fdm-0.4"}
    data.images = {"molds": None}
    data.views = {}
    out = _casting(data)
    assert out.startswith("<div class='keep'><h2>Casting plan</h2><p>Process profile")
