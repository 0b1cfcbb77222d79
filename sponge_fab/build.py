"""``build``: the whole pipeline, design -> body -> molds -> analytical -> FE -> report, written
into one output folder atomically (a failed build leaves an earlier good folder untouched).

Each stage is a function of the :class:`BuildContext`; it reads what earlier stages put there and
adds its own results. None reaches back.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from sponge_fab.analytical import CellPrediction, predict
from sponge_fab.design import Design, load_design
from sponge_fab.errors import DesignError, SpongeError, StageError
from sponge_fab.export.atomic import atomic_output_dir, check_output_dir
from sponge_fab.export.body import body_part
from sponge_fab.export.manifest import Manifest
from sponge_fab.export.writers import write_part
from sponge_fab.mesh import FIDELITIES
from sponge_fab.planning import pressure_windows
from sponge_fab.profiles import load_profile
from sponge_fab.report import Check, ReportData, render_report

REPORT_NAME = "report.html"
CHECK_LABELS = {
    "is_volume": "every part is a closed volume",
    "interference": "no two parts interfere in cast pose (mm³)",
    "clearance": "clearance between mating parts respected (mm³ of overlap when grown)",
    "enclosed_volume": "space enclosed per pour equals the body region (relative error)",
    "withdrawal": "every part withdraws along its pull direction (undercut points)",
    "registration": "registration keys locate the halves",
    "min_cast_wall": "cast walls not below the process's minimum (mm)",
}
LIBRARIES = ("sponge-fab", "numpy", "scipy", "cadquery", "manifold3d", "trimesh", "ngsolve",
             "pydantic", "matplotlib")


@dataclass(frozen=True)
class BuildOptions:
    """What to run: ``fe`` False skips the FE stage; ``fidelity`` picks the FE mesh."""

    fe: bool = True
    fidelity: str = "default"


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
        detail = "; ".join(f"{c.subject}: {c.value:.3g}" for c in mine[:3])
        ctx.checks.append(Check(f"molds: {CHECK_LABELS.get(name, name)}", status,
                                f"{len(mine)} checked — {detail}" + (" …" if len(mine) > 3 else "")))
        ctx.warnings.extend(f"mold check {c.name} ({c.subject}): {c.detail}"
                            for c in mine if c.status == "warn")
    bed = molds.profile["bed_mm"]
    sizes = {p.name: p.print_size_mm() for p in molds.parts}
    largest = max(sizes, key=lambda k: max(sizes[k]))
    ctx.checks.append(Check("molds: every part fits the printer bed", "pass",
                            f"largest {largest} {' x '.join(f'{v:.0f}' for v in sizes[largest])} mm "
                            f"on a {' x '.join(f'{v:g}' for v in bed)} mm bed"))


def _analytical(ctx: BuildContext) -> None:
    ctx.analytical = predict(ctx.design)
    ctx.windows = pressure_windows(ctx.design, cells=ctx.analytical)
    ctx.warnings.extend(ctx.design.warnings())
    ctx.warnings.extend(ctx.windows.warnings)
    min_wall = load_profile(ctx.design.process).get("min_cast_wall_mm", 0.0)
    thin = [(c.row, c.col) for c in ctx.design.cells if c.h < min_wall]
    if thin:
        ctx.warnings.append(f"{len(thin)} cell walls are thinner than the {ctx.design.process} "
                            f"process's minimum of {min_wall:g} mm: {thin[:6]}")
    ctx.manifest.add_cell_data({
        (c.row, c.col): {"analytical": {"pcr_kpa": round(c.pcr_kpa, 6), "n": c.buckling.n,
                                        "m": c.buckling.m}}
        for c in ctx.analytical
    })


def _fe(ctx: BuildContext) -> None:
    if not ctx.options.fe:
        return
    from sponge_fab.solve import RATIO_FLAG, write_outputs
    from sponge_fab.solve.coverage import analyse_every_cell

    result, run = analyse_every_cell(ctx.design, fidelity=ctx.options.fidelity)
    fe_dir = ctx.out / "fe"
    paths = write_outputs(result, run, fe_dir)
    ctx.fe = result
    for p in paths:
        if p.name.endswith(".png") and "conv" in p.name:
            ctx.images["fe_convergence"] = p
        elif p.name.endswith(".png"):
            ctx.images.setdefault("fe_mode", p)
    ctx.manifest.add_cell_data({
        (c.row, c.col): {"fe": {"pcr_kpa": None if c.pcr_kpa is None else round(c.pcr_kpa, 6),
                                "n": c.n_at_pcr if c.n_at_pcr is not None else c.n,
                                "n_mode1": c.n, "share_mode1": round(c.share, 4),
                                "orientation_deg": round(c.orientation_deg, 1),
                                "participates": c.participates}}
        for c in result.cells
    })
    for c in result.flagged:
        ctx.warnings.append(
            f"cell ({c.row},{c.col}): FE and analytical pcr differ by more than "
            f"{100 * RATIO_FLAG:.0f} % (FE {c.pcr_kpa:.3f} kPa vs {c.analytical_kpa:.3f} kPa); "
            "believe the FE value")
    ctx.warnings.extend(result.notes)
    ctx.checks.append(Check(
        "FE mesh convergence", "pass" if result.convergence is None
        or abs(result.convergence.rel_diff) < 0.05 else "warn",
        "not run" if result.convergence is None else
        f"{result.convergence.pcr_kpa:.4f} vs {result.convergence.refined_pcr_kpa:.4f} kPa "
        f"({100 * result.convergence.rel_diff:+.2f} %)"))


def _export(ctx: BuildContext) -> None:
    """Write body and molds now that every prediction is in the metadata they carry."""
    record = write_part(ctx.body, ctx.out, ctx.manifest.metadata)
    ctx.manifest.add_part(record)
    vol = record.volume_mm3
    ctx.checks.insert(0, Check(
        "body is a closed volume of the expected size (STL, STEP, 3MF read back)", "pass",
        f"{min(vol.values()) / 1e3:.3f}–{max(vol.values()) / 1e3:.3f} cm³ against the closed form "
        f"{ctx.body.expected_volume_mm3 / 1e3:.3f} cm³"))
    if ctx.molds is not None:
        from sponge_fab.casting import write_molds

        molds, checks = ctx.molds
        write_molds(ctx.design, ctx.out, ctx.manifest, molds, checks)


def _report(ctx: BuildContext) -> None:
    from sponge_fab.analytical.designspace import design_space, plot_map
    from sponge_fab.report import figures

    pics = ctx.out / "report_files"
    pics.mkdir()
    d = ctx.design
    from sponge_fab.geometry import body_manifold

    ctx.images["body"] = figures.body_cutaway(body_manifold(d), pics / "body.png",
                                              f"{d.name}: body, cut at mid-depth")
    key = {(c.row, c.col): c for c in ctx.analytical}
    ctx.images["lattice"] = figures.lattice_map(
        d, {k: c.pcr_kpa for k, c in key.items()}, {k: c.buckling.n for k, c in key.items()},
        pics / "cells.png", "analytical p_cr per cell")
    curves = design_space(points=150, d_over_r=d.d / d.R, nu=d.material.nu, model=d.model)
    plot_map(curves, pics / "map.png", d, model=d.model)
    ctx.images["map"] = pics / "map.png"
    if ctx.molds is not None:
        molds, _ = ctx.molds
        from sponge_fab.geometry.mesh import to_trimesh

        ctx.images["molds"] = figures.exploded(
            [(p.name, to_trimesh(p.solid)) for p in molds.parts], pics / "molds.png",
            f"{d.name}: mold parts in cast pose, exploded")
    data = report_data(ctx)
    (ctx.out / REPORT_NAME).write_text(render_report(data))


STAGES: tuple[tuple[str, Stage], ...] = (
    ("body", _body),
    ("molds", _molds),
    ("analytical", _analytical),
    ("fe", _fe),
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


def build(design_file: Path, out: Path, options: BuildOptions = BuildOptions(),
          on_stage: Callable[[str], None] | None = None) -> dict:
    """Run the pipeline for ``design_file`` into ``out`` and return the manifest as data.

    Bad input raises :class:`~sponge_fab.errors.DesignError` before anything is written; a failing
    stage raises :class:`StageError` naming the stage, and ``out`` is left as it was.
    """
    if options.fidelity not in FIDELITIES:
        raise DesignError(f"--fidelity = {options.fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    design = load_design(design_file)
    check_output_dir(out)
    sha = design_sha256(design_file)
    with atomic_output_dir(out) as tmp:
        ctx = BuildContext(design, sha, tmp, options, Manifest.for_design(design))
        for name, stage in STAGES:
            if on_stage:
                on_stage(name)
            t0 = time.perf_counter()
            try:
                stage(ctx)
            except SpongeError as exc:
                raise type(exc)(f"stage '{name}' failed: {exc}") from None
            except Exception as exc:  # noqa: BLE001 - any failure of a stage is reported as such
                raise StageError(f"stage '{name}' failed: {type(exc).__name__}: {exc}") from exc
            ctx.timings[name] = time.perf_counter() - t0
        result = _finish(ctx)
    return result


def _finish(ctx: BuildContext) -> dict:
    """Write the manifest (the last file) and return it as data."""
    m = ctx.manifest
    m.add_section("build", {
        "design_file_sha256": ctx.design_sha256,
        "options": {"fe": ctx.options.fe, "fidelity": ctx.options.fidelity},
        "versions": library_versions(),
        "timings_s": {k: round(v, 3) for k, v in ctx.timings.items()},
        "report": REPORT_NAME,
        "checks": [{"name": c.name, "status": c.status, "detail": c.detail} for c in ctx.checks],
        "warnings": list(ctx.warnings),
    })
    m.add_section("actuation", ctx.windows.as_dict())
    if ctx.fe is not None:
        fe = ctx.fe.as_dict()
        m.add_section("fe", {k: fe[k] for k in ("model", "supports", "fidelity", "dofs", "pcr_kpa",
                                                 "pattern", "modes", "convergence", "notes",
                                                 "flagged_cells", "ratio_flag_threshold")
                             if k in fe})
    m.write(ctx.out)
    return m.as_dict()


def report_data(ctx: BuildContext) -> ReportData:
    """What the report shows, taken from the context (nothing is recomputed)."""
    fe_cells = {(c.row, c.col): c for c in ctx.fe.cells} if ctx.fe is not None else {}
    cells = []
    for c in ctx.analytical:
        entry = {"row": c.row, "col": c.col, "h_mm": c.h_mm,
                 "analytical": {"pcr_kpa": c.pcr_kpa, "n": c.buckling.n}, "fe": None}
        f = fe_cells.get((c.row, c.col))
        if f is not None and f.pcr_kpa is not None:
            entry["fe"] = {"pcr_kpa": f.pcr_kpa, "n": f.n_at_pcr if f.n_at_pcr is not None else f.n,
                           "share": f.share}
            entry["agree"] = not f.flag
        elif f is not None:
            entry["fe_reached"] = False
        cells.append(entry)
    windows = []
    for w in ctx.windows.windows:
        windows.append({
            "label": f"group {w.lower + 1} buckled, group {w.lower + 2} not (predicted, with the "
                     f"±{100 * ctx.windows.margin.rel:.0f} % model margin)",
            "lo_kpa": w.buckling.lo_kpa, "hi_kpa": w.buckling.hi_kpa, "ok": w.buckling.selective,
            "note": f"model edges {w.predicted.lo_kpa:.2f}–{w.predicted.hi_kpa:.2f} kPa"})
        if w.grasp is not None:
            windows.append({
                "label": f"group {w.lower + 1} grasps, group {w.lower + 2} does not "
                         f"({ctx.windows.grasp_source})",
                "lo_kpa": w.grasp.lo_kpa, "hi_kpa": w.grasp.hi_kpa, "ok": w.grasp.selective,
                "note": "user-supplied grasp pressures"})
    fe = None
    if ctx.fe is not None:
        r = ctx.fe
        conv = None
        if r.convergence is not None:
            conv = {"pcr_kpa": r.convergence.pcr_kpa, "pcr_refined_kpa": r.convergence.refined_pcr_kpa,
                    "rel_diff": r.convergence.rel_diff}
        fe = {"model": f"{r.model} ({r.supports}, {r.fidelity} mesh)", "dofs": r.dofs,
              "pattern": r.pattern, "modes": [{"pcr_kpa": m.pcr_kpa, "pattern": m.pattern}
                                              for m in r.modes[:6]],
              "convergence": conv, "note": " ".join(r.notes)}
    casting = None
    if ctx.molds is not None:
        sec = ctx.manifest.sections.get("casting", {})
        casting = {
            "profile": sec.get("process", ctx.design.process), "strategy": sec.get("strategy", ""),
            "parts": [{"name": p.name, "pour": p.pour} for p in ctx.molds[0].parts],
            "pours": [{"pour": p["name"], "region": p["region"], "volume_ml": p["fill_ml"],
                       "mix_ml": p["mix_ml"], "mix_g": p["mix_g"]} for p in sec.get("pours", [])],
            "steps": sec.get("steps", []),
            "waste_margin": sec.get("pours", [{}])[0].get("waste_margin", 0.0),
        }
    return ReportData(
        design=ctx.design, design_sha256=ctx.design_sha256, cells=cells, windows=windows, fe=fe,
        casting=casting, checks=ctx.checks, warnings=ctx.warnings, images=ctx.images,
        versions=library_versions(),
        fe_skipped_reason="--no-fe was given" if not ctx.options.fe else None,
    )


__all__ = ["BuildOptions", "FIDELITIES", "build"]
