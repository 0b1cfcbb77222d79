"""``build``: the whole pipeline, design -> body -> molds -> analytical -> FE -> report, written
into one output folder atomically (a failed build leaves an earlier good folder untouched).

Each stage is a function of the :class:`BuildContext`; it reads what earlier stages put there and
adds its own results. None reaches back.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sponge_fab import progress
from sponge_fab.analytical import CellPrediction, predict
from sponge_fab.casting.layout import check_moldable
from sponge_fab.choices import check_build_options
from sponge_fab.design import Design, load_design
from sponge_fab.errors import DesignError, SpongeError, StageError
from sponge_fab.export.atomic import MANIFEST_NAME, atomic_output_dir
from sponge_fab.export.body import body_part
from sponge_fab.export.manifest import Manifest
from sponge_fab.export.writers import write_part
from sponge_fab.mesh import FIDELITIES
from sponge_fab.mesh.budget import check_size
from sponge_fab.planning import pressure_windows
from sponge_fab.profiles import load_profile
from sponge_fab.report import Check, ReportData, render_report

if TYPE_CHECKING:
    from sponge_fab.solve import FEResult

REPORT_NAME = "report.html"
CHECK_LABELS = {
    "is_volume": "every part is a closed volume",
    "interference": "no two parts interfere in cast pose",
    "clearance": "clearance between mating parts respected (overlap when grown)",
    "enclosed_volume": "space enclosed per pour equals the body region",
    "withdrawal": "every part withdraws along its pull direction (undercut points)",
    "registration": "registration keys locate the halves (overlap when shifted)",
    "min_cast_wall": "cast walls not below the process's minimum",
}


def _mm3(v: float) -> str:
    """A volume for the checks table: rounding noise (-2.2e-15) reads as 0."""
    return "0 mm³" if abs(v) < 5e-3 else f"{v:,.3g} mm³" if abs(v) < 1000 else f"{v / 1000:,.1f} cm³"


CHECK_VALUES = {  # each check's value with its unit (casting.checks: what each value is)
    "is_volume": _mm3,
    "interference": _mm3,
    "clearance": _mm3,
    "enclosed_volume": lambda v: f"{100 * v:+.3f} %",
    "withdrawal": lambda v: f"{v:.0f}",
    "registration": _mm3,
    "min_cast_wall": lambda v: f"{v:g} mm",
}
STAGE_LABELS = {
    "body": "body geometry",
    "molds": "casting molds and their checks",
    "analytical": "analytical model",
    "fe": "meshing and FE buckling analysis",
    "nonlinear": "nonlinear inflation (solid, volume controlled)",
    "export": "writing STEP / STL / 3MF",
    "report": "report",
}
# The libraries whose results the outputs carry (only what the code imports).
LIBRARIES = (
    "sponge-fab",
    "numpy",
    "scipy",
    "cadquery",
    "manifold3d",
    "trimesh",
    "ngsolve",
    "meshio",
    "pydantic",
    "matplotlib",
    "vtk",
    "plotly",
)


@dataclass(frozen=True)
class BuildOptions:
    """What to run: ``fe`` False skips the FE stage; ``fidelity`` picks the FE mesh,
    ``mesh_check`` its convergence evidence, ``walls`` how the body is held (all three as in
    :func:`sponge_fab.solve.analyse`); ``nonlinear`` adds the nonlinear inflation (``sponge-fab
    inflate`` of the walled body, coarse solid mesh): minutes, so off by default."""

    fe: bool = True
    fidelity: str = "default"
    nonlinear: bool = False
    mesh_check: str = "auto"
    walls: str = "clamped"


@dataclass(frozen=True)
class BuildResult:
    """What :func:`build` made: the output folder and its manifest and report, the design, the
    analytical prediction of every cell, the FE result (None with ``fe=False``), the checks, the
    warnings, and every file written (paths relative to ``out``, as in the manifest's ``files``).
    ``manifest`` is the written ``manifest.json`` as data (the same numbers, serialised)."""

    out: Path
    design: Design
    analytical: tuple[CellPrediction, ...]
    fe: FEResult | None  # sponge_fab.solve is imported only when the FE stage runs
    checks: tuple[Check, ...]
    warnings: tuple[str, ...]
    files: tuple[str, ...]
    manifest: dict[str, Any]

    @property
    def manifest_path(self) -> Path:
        return self.out / MANIFEST_NAME

    @property
    def report_path(self) -> Path:
        return self.out / REPORT_NAME


@dataclass
class BuildContext:
    """Everything the stages produce, in the order they produce it."""

    design: Design
    design_sha256: str
    out: Path  # the temporary folder being filled
    options: BuildOptions
    manifest: Manifest
    analytical: list[CellPrediction] = field(default_factory=list)
    windows: Any = None
    body: Any = None  # the body Part (mesh + solid), checked, not yet written
    molds: Any = None  # (MoldSet, mold checks)
    fe: Any = None  # FEResult
    fe_run: Any = None  # the FE stage's ModelRun (mesh and mode shapes), for the report's 3-D view
    model_uncertainty: str = ""  # the shell-solid line (solve.uncertainty), when the FE stage ran
    tolerance: Any = None  # sweep.tolerance.ToleranceResult (None when the profile gives no tolerances)
    nonlinear: Any = None  # solve.inflate.InflationResult (None without --nonlinear)
    checks: list[Check] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    images: dict[str, Path] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


Stage = Callable[[BuildContext], None]


def _body(ctx: BuildContext) -> None:
    ctx.body = body_part(ctx.design)  # built and checked in memory; written in _export


def _molds(ctx: BuildContext) -> None:
    from sponge_fab.casting import build_molds, run_all
    from sponge_fab.casting.checks import require_passed

    molds = build_molds(ctx.design)
    checks = run_all(ctx.design, molds)
    require_passed(ctx.design, checks)
    ctx.molds = (molds, checks)
    names = dict.fromkeys(c.name for c in checks)  # first-seen order
    for name in names:
        mine = [c for c in checks if c.name == name]
        status = "warn" if any(c.status == "warn" for c in mine) else "pass"
        show = CHECK_VALUES.get(name, lambda v: f"{v:.3g}")
        detail = "; ".join(f"{c.subject}: {show(c.value)}" for c in mine[:3])
        ctx.checks.append(
            Check(
                f"molds: {CHECK_LABELS.get(name, name)}",
                status,
                f"{len(mine)} checked — {detail}" + (" …" if len(mine) > 3 else ""),
            )
        )
        ctx.warnings.extend(
            f"mold check {c.name} ({c.subject}): {c.detail}" for c in mine if c.status == "warn"
        )
    bed = molds.profile.bed_mm
    sizes = {p.name: p.print_size_mm() for p in molds.parts}
    largest = max(sizes, key=lambda k: max(sizes[k]))
    ctx.checks.append(
        Check(
            "molds: every part fits the printer bed",
            "pass",
            f"largest {largest} {' x '.join(f'{v:.0f}' for v in sizes[largest])} mm "
            f"on a {' x '.join(f'{v:g}' for v in bed)} mm bed",
        )
    )


def _analytical(ctx: BuildContext) -> None:
    ctx.analytical = predict(ctx.design)
    ctx.windows = pressure_windows(ctx.design, cells=ctx.analytical)
    ctx.warnings.extend(ctx.design.warnings())
    ctx.warnings.extend(ctx.windows.warnings)
    _tolerance(ctx)
    # Walls thinner than the process casts: the molds stage's min_cast_wall check warns (one rule).
    ctx.manifest.add_cell_data(
        {
            (c.row, c.col): {
                "analytical": {"pcr_kpa": round(c.pcr_kpa, 6), "n": c.buckling.n, "m": c.buckling.m}
            }
            for c in ctx.analytical
        }
    )


# Monte Carlo samples of the report's fabrication-tolerance section (analytical model, fixed seed:
# the same design gives the same numbers); about 1-2 s for a 4 x 4 design.
TOLERANCE_SAMPLES = 1000
NONLINEAR_FIDELITY = "coarse"  # the nonlinear stage's solid mesh


def _tolerance(ctx: BuildContext) -> None:
    """Probability that each pressure window stays open under the process's fabrication errors."""
    from sponge_fab.sweep.tolerance import tolerance_summary

    if load_profile(ctx.design.process).tolerances is None:
        ctx.warnings.append(
            f"no fabrication-tolerance section: process profile {ctx.design.process!r} has no "
            "'tolerances' block (see molds/fdm-0.4.yaml for one)"
        )
        return
    ctx.tolerance = tolerance_summary(ctx.design, samples=TOLERANCE_SAMPLES, seed=0)
    ctx.manifest.add_section("tolerance", ctx.tolerance.as_dict())


def _fe(ctx: BuildContext) -> None:
    if not ctx.options.fe:
        return
    from sponge_fab.solve import analyse, write_outputs
    from sponge_fab.solve.advice import fe_warnings
    from sponge_fab.solve.uncertainty import model_uncertainty

    opts = ctx.options
    result, run = analyse(ctx.design, fidelity=opts.fidelity, mesh_check=opts.mesh_check, walls=opts.walls)
    fe_dir = ctx.out / "fe"
    paths = write_outputs(result, run, fe_dir)
    ctx.fe, ctx.fe_run = result, run
    ctx.model_uncertainty = model_uncertainty(ctx.design, result)
    for p in paths:
        if p.name.endswith(".png") and "conv" in p.name:
            ctx.images["fe_convergence"] = p
        elif p.name.endswith(".png"):
            ctx.images.setdefault("fe_mode", p)
    ctx.manifest.add_cell_data({(c.row, c.col): {"fe": fe_cell_record(c)} for c in result.cells})
    ctx.warnings.extend(fe_warnings(result))
    ctx.warnings.extend(result.notes)
    missing = result.unreached
    ctx.checks.append(
        Check(
            "FE: every cell has a buckling pressure (pcr and n from the same mode)",
            "fail" if missing else "pass",
            f"{len(result.cells) - len(missing)} of {len(result.cells)} cells reached in "
            f"{len(result.windows)} spectral window(s)"
            + "".join(f"; ({c.row},{c.col}): {c.unreached}" for c in missing[:3]),
        )
    )
    ctx.checks.append(
        Check(
            "FE mesh convergence",
            "pass" if result.convergence is not None and abs(result.convergence.change) < 0.05 else "warn",
            "not run (--mesh-check off)" if result.convergence is None else result.convergence.summary(),
        )
    )


def fe_cell_record(c) -> dict:
    """A cell's FE record for the manifest and the parts' metadata: pcr, n, share and orientation
    of ONE mode (the lowest that moves the cell); mode-1 readings under their own keys."""

    def r(v, nd=6):
        return None if v is None else round(v, nd)

    return {
        "mode": c.mode,
        "pcr_kpa": r(c.pcr_kpa),
        "n": c.n,
        "share": r(c.share, 4),
        "orientation_deg": r(c.orientation_deg, 1),
        "n_mode1": c.n_mode1,
        "share_mode1": round(c.share_mode1, 4),
        "participates_mode1": c.participates_mode1,
        **({"unreached": c.unreached} if c.unreached else {}),
    }


def _nonlinear(ctx: BuildContext) -> None:
    """The inflation path of the walled body (``sponge-fab inflate`` at the coarse solid mesh, to
    twice the linear volume change at the analytical pcr) into ``inflate/``: pcr from the path, the
    pattern, the pore widths and, for cells with an ``actuation.object_diameter``, the contact
    onsets, which then serve the grasp windows where no measured grasp is given."""
    if not ctx.options.nonlinear:
        return
    from sponge_fab.planning.onsets import PREDICTED
    from sponge_fab.solve.inflate import inflate
    from sponge_fab.solve.inflate_output import PathWriter, result_dict, write_summary

    folder = ctx.out / "inflate"
    writer = PathWriter(folder)
    result = inflate(ctx.design, fidelity=NONLINEAR_FIDELITY, on_step=writer)
    analytical_kpa = min(c.pcr_kpa for c in ctx.analytical)
    write_summary(result, analytical_kpa, folder)
    ctx.nonlinear = result
    ctx.images["pv"] = folder / "pv.png"
    if result.pores:
        ctx.images["pores"] = folder / "pores.png"
    record = result_dict(result, analytical_kpa)
    keys = ("model", "supports", "fidelity", "dofs", "pcr_kpa", "pcr_rule", "pattern", "imperfection")
    ctx.manifest.add_section("nonlinear", {k: record[k] for k in keys} | {"folder": "inflate"})
    ctx.manifest.add_cell_data(
        {
            (c["row"], c["col"]): {
                "nonlinear": {
                    "object_diameter_mm": c["object_diameter_mm"],
                    "contact_kpa": c["contact_kpa"],
                    "n": c["n"],
                }
            }
            for c in record["cells"]
        }
    )
    last = result.points[-1]
    ctx.checks.append(
        Check(
            "nonlinear: the inflation path reached its end",
            "fail" if result.stopped else "pass",
            result.stopped
            or f"{len(result.points) - 1} steps to dV = {last.dv_mm3 / 1000:.3f} ml, "
            f"p = {last.p_kpa:.3f} kPa",
        )
    )
    ctx.checks.append(
        Check(
            "nonlinear: pcr read from the path",
            "pass" if result.pcr_kpa is not None else "warn",
            f"{result.pcr_kpa:.3f} kPa ({result.pcr.rule}), analytical {analytical_kpa:.3f} kPa"
            if result.pcr_kpa is not None and result.pcr is not None
            else f"the path ends before buckling, at p = {last.p_kpa:.3f} kPa (analytical pcr "
            f"{analytical_kpa:.3f} kPa): run sponge-fab inflate --to-volume ML for a longer path",
        )
    )
    ctx.warnings.extend(f"nonlinear: {n}" for n in result.notes if not n.startswith("pcr:"))
    if ctx.checks[-1].status != "pass":
        ctx.warnings.append(f"nonlinear: no pcr read: {ctx.checks[-1].detail}")
    onsets = {cell: onset for cell, (_, onset) in result.objects.items() if onset is not None}
    missed = sorted(cell for cell, (_, onset) in result.objects.items() if onset is None)
    if missed:
        ctx.warnings.append(
            "nonlinear: the pores of cells " + ", ".join(f"({r},{c})" for r, c in missed) + " do not "
            "reach their objects on the path; their grasp pressures are not predicted"
        )
    elif onsets:
        try:
            ctx.windows = pressure_windows(ctx.design, cells=ctx.analytical, onsets=onsets)
        except DesignError as exc:  # a cell with neither a measured grasp nor an onset
            ctx.warnings.append(f"nonlinear: the grasp windows keep their data: {exc}")
        else:
            if ctx.windows.windows and PREDICTED in (ctx.windows.grasp_source or ""):
                ctx.warnings.append(
                    "grasp windows use predicted contact onsets (nonlinear FE) where no measured "
                    "grasp is given: an onset is where the pore reaches the object, not a holding force"
                )


def _export(ctx: BuildContext) -> None:
    """Write body and molds now that every prediction is in the metadata they carry."""
    record = write_part(ctx.body, ctx.out, ctx.manifest.metadata)
    ctx.manifest.add_part(record)
    vol = record.volume_mm3
    ctx.checks.insert(
        0,
        Check(
            "body is a closed volume of the expected size (STL, STEP, 3MF read back)",
            "pass",
            f"{min(vol.values()) / 1e3:.3f}–{max(vol.values()) / 1e3:.3f} cm³ against the closed form "
            f"{ctx.body.expected_volume_mm3 / 1e3:.3f} cm³",
        ),
    )
    if ctx.molds is not None:
        from sponge_fab.casting import write_molds

        molds, checks = ctx.molds
        write_molds(ctx.design, ctx.out, ctx.manifest, molds, checks)


def _report(ctx: BuildContext) -> None:
    from sponge_fab.analytical.designspace import design_space, plot_map
    from sponge_fab.geometry import body_manifold
    from sponge_fab.geometry.mesh import to_trimesh
    from sponge_fab.report import figures, views

    pics = ctx.out / "report_files"
    pics.mkdir()
    d = ctx.design
    body = body_manifold(d)
    ctx.images["body"] = figures.body_cutaway(body, pics / "body.png", f"{d.name}: body, cut at mid-depth")
    key = {(c.row, c.col): c for c in ctx.analytical}
    ctx.images["lattice"] = figures.lattice_map(
        d,
        {k: c.pcr_kpa for k, c in key.items()},
        {k: c.buckling.n for k, c in key.items()},
        pics / "cells.png",
        "analytical $p_{cr}$ per cell",
    )
    curves = design_space(points=150, d_over_r=d.d / d.R, nu=d.material.nu, model=d.model)
    plot_map(curves, pics / "map.png", d, model=d.model)
    ctx.images["map"] = pics / "map.png"
    view_html = {"body": views.body_view(d, body)}
    if ctx.molds is not None:
        parts = [(p.name, p.pour, p.pull, to_trimesh(p.solid)) for p in ctx.molds[0].parts]
        ctx.images["molds"] = figures.exploded(parts, pics / "molds.png", f"{d.name}: mold parts, exploded")
        view_html["molds"] = views.molds_view(d, parts)
    if ctx.fe_run is not None:
        view_html["fe_modes"] = views.modes_view(ctx.fe, ctx.fe_run)
    data = report_data(ctx, view_html)
    (ctx.out / REPORT_NAME).write_text(render_report(data))


STAGES: tuple[tuple[str, Stage], ...] = (
    ("body", _body),
    ("molds", _molds),
    ("analytical", _analytical),
    ("fe", _fe),
    ("nonlinear", _nonlinear),
    ("export", _export),
    ("report", _report),
)


def design_sha256(path: Path) -> str:
    """SHA-256 of the design file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def library_versions() -> dict[str, str]:
    """Installed versions of the tool and the libraries whose results it carries."""
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def build(
    design_file: Design | str | Path,
    out: str | Path,
    options: BuildOptions = BuildOptions(),
    on_stage: Callable[[str], None] | None = None,
) -> BuildResult:
    """Run the pipeline for a design (a :class:`Design` or the path of a design file) into ``out``
    and return what was made (:class:`BuildResult`).

    Bad input raises :class:`~sponge_fab.errors.DesignError` before anything is written; a failing
    stage raises :class:`StageError` naming the stage, and ``out`` is left as it was. The
    manifest's ``design_file_sha256`` is that of the file, or of the design's canonical JSON when a
    :class:`Design` is given. Each stage (and the FE stage's sub-steps) is a
    :func:`sponge_fab.progress.step`, shown when the caller opened
    :func:`sponge_fab.progress.reporting`; ``on_stage`` is called with each stage's name.
    """
    check_build_options(options.fidelity, options.mesh_check, options.walls)
    out = Path(out)
    protect: tuple[Path, ...] = ()
    if isinstance(design_file, Design):
        design = design_file
        canonical = json.dumps(design.model_dump(mode="json"), sort_keys=True).encode()
        sha = hashlib.sha256(canonical).hexdigest()
    else:
        design = load_design(design_file)
        sha = design_sha256(Path(design_file))
        protect = (Path(design_file),)
    check_moldable(design, load_profile(design.process))  # before any work (and any CAD)
    if options.fe:  # the FE models' size bound, before the body is made (mesh/budget.py)
        check_size(design, "shell", options.fidelity)
    if options.nonlinear:
        check_size(design, "solid", NONLINEAR_FIDELITY)
    with atomic_output_dir(out, protect=protect) as tmp:  # checks OUT first, and again at the swap
        ctx = BuildContext(design, sha, tmp, options, Manifest.for_design(design))
        for name, stage in STAGES:
            if on_stage:
                on_stage(name)
            t0 = time.perf_counter()
            label = (
                "FE stage skipped (--no-fe)"
                if name == "fe" and not options.fe
                else "nonlinear stage not run (--nonlinear adds it)"
                if name == "nonlinear" and not options.nonlinear
                else STAGE_LABELS.get(name, name)
            )
            try:
                with progress.step(label):
                    stage(ctx)
            except SpongeError as exc:
                raise type(exc)(f"stage '{name}' failed: {exc}") from None
            except Exception as exc:  # noqa: BLE001 - any failure of a stage is reported as such
                raise StageError(f"stage '{name}' failed: {type(exc).__name__}: {exc}") from exc
            ctx.timings[name] = time.perf_counter() - t0
        manifest = _finish(ctx)
    return BuildResult(
        out,
        design,
        tuple(ctx.analytical),
        ctx.fe,
        tuple(ctx.checks),
        tuple(ctx.warnings),
        tuple(f["path"] for f in manifest["files"]),
        manifest,
    )


def _finish(ctx: BuildContext) -> dict:
    """Write the manifest (the last file) and return it as data, as written."""
    m = ctx.manifest
    m.add_section(
        "build",
        {
            "design_file_sha256": ctx.design_sha256,
            "options": {
                "fe": ctx.options.fe,
                "fidelity": ctx.options.fidelity,
                "nonlinear": ctx.options.nonlinear,
            },
            "versions": library_versions(),
            "timings_s": {k: round(v, 3) for k, v in ctx.timings.items()},
            "report": REPORT_NAME,
            "checks": [{"name": c.name, "status": c.status, "detail": c.detail} for c in ctx.checks],
            "warnings": list(ctx.warnings),
        },
    )
    m.add_section("actuation", ctx.windows.as_dict())
    if ctx.fe is not None:
        fe = ctx.fe.as_dict()
        m.add_section(
            "fe",
            {
                k: fe[k]
                for k in (
                    "model",
                    "supports",
                    "load",
                    "fidelity",
                    "dofs",
                    "pcr_kpa",
                    "pattern",
                    "modes",
                    "windows",
                    "convergence",
                    "notes",
                    "flagged_cells",
                    "unreached_cells",
                    "ratio_flag_threshold",
                )
                if k in fe
            }
            | {"model_uncertainty": ctx.model_uncertainty},
        )
    return json.loads(m.write(ctx.out).read_text())


def report_data(ctx: BuildContext, views: dict[str, str] | None = None) -> ReportData:
    """What the report shows, taken from the stages' results in the context (nothing is read back
    from the manifest; the casting plan comes from the same MoldSet functions the manifest uses)."""
    fe_cells = {(c.row, c.col): c for c in ctx.fe.cells} if ctx.fe is not None else {}
    cells = []
    for c in ctx.analytical:
        entry = {
            "row": c.row,
            "col": c.col,
            "h_mm": c.h_mm,
            "analytical": {"pcr_kpa": c.pcr_kpa, "n": c.buckling.n},
            "fe": None,
        }
        f = fe_cells.get((c.row, c.col))
        if f is not None and f.pcr_kpa is not None:
            entry["fe"] = {"mode": f.mode, "pcr_kpa": f.pcr_kpa, "n": f.n, "share": f.share}
            entry["agree"] = not f.flag and f.n == c.buckling.n
        elif f is not None:
            entry["fe_reached"] = False
            entry["fe_reason"] = f.unreached
        cells.append(entry)
    windows = []
    for w in ctx.windows.windows:
        windows.append(
            {
                "label": f"group {w.lower + 1} buckled, group {w.lower + 2} not (predicted, with the "
                f"±{100 * ctx.windows.margin.rel:.0f} % model margin)",
                "lo_kpa": w.buckling.lo_kpa,
                "hi_kpa": w.buckling.hi_kpa,
                "ok": w.buckling.selective,
                "note": f"model edges {w.predicted.lo_kpa:.2f}–{w.predicted.hi_kpa:.2f} kPa",
            }
        )
        if w.grasp is not None:
            windows.append(
                {
                    "label": f"group {w.lower + 1} grasps, group {w.lower + 2} does not "
                    f"({ctx.windows.grasp_source})",
                    "lo_kpa": w.grasp.lo_kpa,
                    "hi_kpa": w.grasp.hi_kpa,
                    "ok": w.grasp.selective,
                    "note": "user-supplied grasp pressures",
                }
            )
    casting = None
    if ctx.molds is not None:
        from sponge_fab.casting import plan
        from sponge_fab.casting.export import pour_entries

        molds = ctx.molds[0]
        pours = pour_entries(ctx.design, molds)
        casting = {
            "profile": molds.profile.name,
            "strategy": molds.strategy,
            "parts": [{"name": p.name, "pour": p.pour} for p in molds.parts],
            "pours": [
                {
                    "pour": p["name"],
                    "region": p["region"],
                    "volume_ml": p["fill_ml"],
                    "mix_ml": p["mix_ml"],
                    "mix_g": p["mix_g"],
                }
                for p in pours
            ],
            "steps": plan.steps(ctx.design, molds),
            "waste_margin": pours[0]["waste_margin"] if pours else 0.0,
        }
    return ReportData(
        design=ctx.design,
        design_sha256=ctx.design_sha256,
        cells=cells,
        windows=windows,
        fe=ctx.fe,
        casting=casting,
        checks=ctx.checks,
        warnings=ctx.warnings,
        images=ctx.images,
        views=dict(views or {}),
        versions=library_versions(),
        fe_skipped_reason="--no-fe was given" if not ctx.options.fe else None,
        tolerance_html=ctx.tolerance.html_fragment() if ctx.tolerance is not None else "",
        nonlinear=ctx.nonlinear,
        model_uncertainty=ctx.model_uncertainty,
    )


__all__ = ["BuildOptions", "BuildResult", "FIDELITIES", "build"]
