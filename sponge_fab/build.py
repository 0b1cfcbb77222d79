"""``build``: the whole pipeline, design -> body -> molds -> analytical -> FE -> report, written
into one output folder atomically (a failed build leaves an earlier good folder untouched).

Each stage is a function of the :class:`BuildContext`; it reads what earlier stages put there and
adds its own results. None reaches back.
"""

from __future__ import annotations

import hashlib
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from sponge_fab.analytical import CellPrediction, predict
from sponge_fab.design import Design, load_design
from sponge_fab.errors import SpongeError, StageError
from sponge_fab.export.atomic import atomic_output_dir, check_output_dir
from sponge_fab.export.body import body_part
from sponge_fab.export.manifest import Manifest
from sponge_fab.export.writers import write_part
from sponge_fab.planning import pressure_windows
from sponge_fab.report import Check, ReportData, render_report

FIDELITIES = ("coarse", "default", "fine")
# FE and analytical pcr of a cell that differ by more than this are flagged (FE is the reference).
FE_AGREEMENT_REL = 0.20
LIBRARIES = ("sponge-fab", "numpy", "scipy", "cadquery", "manifold3d", "trimesh", "gmsh", "ngsolve",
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
    body: Any = None  # trimesh of the body
    molds: Any = None
    fe: Any = None
    checks: list[Check] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    images: dict[str, Path] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


Stage = Callable[[BuildContext], None]


def _body(ctx: BuildContext) -> None:
    part = body_part(ctx.design)
    record = write_part(part, ctx.out, ctx.manifest.metadata)
    ctx.manifest.add_part(record)
    ctx.body = part.mesh
    vol = record.volume_mm3
    ctx.checks.append(Check("body is a closed volume (STL, STEP, 3MF read back)", "pass",
                            f"{min(vol.values()) / 1e3:.3f}–{max(vol.values()) / 1e3:.3f} cm³, "
                            f"closed form {part.expected_volume_mm3 / 1e3:.3f} cm³"))


def _analytical(ctx: BuildContext) -> None:
    ctx.analytical = predict(ctx.design)
    ctx.windows = pressure_windows(ctx.design, cells=ctx.analytical)
    ctx.warnings.extend(ctx.design.warnings())
    ctx.warnings.extend(ctx.windows.warnings)
    for w in ctx.windows.windows:
        if not w.buckling.selective:
            ctx.warnings.append(
                f"groups {w.lower + 1} and {w.lower + 2}: their buckling pressures overlap once the "
                f"model's ±{100 * ctx.windows.margin.rel:.0f} % error is allowed for "
                f"({w.buckling.lo_kpa:.2f}–{w.buckling.hi_kpa:.2f} kPa): selective actuation may fail"
            )


STAGES: tuple[tuple[str, Stage], ...] = (
    ("body", _body),
    ("analytical", _analytical),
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
        from sponge_fab.errors import DesignError

        raise DesignError(f"--fidelity = {options.fidelity!r}: must be one of {', '.join(FIDELITIES)}")
    design = load_design(design_file)
    check_output_dir(out)
    sha = design_sha256(design_file)
    try:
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
    except PermissionError as exc:
        raise StageError(f"-o {out}: cannot write the output folder ({exc.strerror})") from None
    return result


def _finish(ctx: BuildContext) -> dict:
    return {"timings_s": ctx.timings,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def report_data(ctx: BuildContext) -> ReportData:
    """What the report shows, taken from the context (nothing is recomputed)."""
    return ReportData(
        design=ctx.design, design_sha256=ctx.design_sha256, cells=[], checks=ctx.checks,
        warnings=ctx.warnings, images=ctx.images, versions=library_versions(),
    )


__all__ = ["BuildOptions", "FIDELITIES", "build", "render_report"]
