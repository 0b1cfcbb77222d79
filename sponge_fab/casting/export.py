"""The molds stage end to end: design -> checked molds -> files, manifest entries, casting.md.

The body is written too (the molds are listed beside it); every mold part is written in print
pose as STL and 3MF, each file read back and checked as a volume by the export layer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from sponge_fab.casting import plan
from sponge_fab.casting.build import build_molds
from sponge_fab.casting.checks import Check, require_passed, run_all, summary
from sponge_fab.casting.model import MOLD_ROLE, MoldPart, MoldSet
from sponge_fab.casting.strategy import DEFAULT_STRATEGY
from sponge_fab.casting.text import casting_text
from sponge_fab.design import Design
from sponge_fab.export import (
    DEFAULT_FORMATS,
    Manifest,
    Part,
    atomic_output_dir,
    check_output_dir,
    write_body,
    write_part,
)
from sponge_fab.geometry.mesh import to_trimesh
from sponge_fab.profiles import ProcessProfile

MOLD_FORMATS: tuple[str, ...] = ("stl", "3mf")
CASTING_TEXT = "casting.md"


def print_settings(profile: ProcessProfile) -> dict[str, str]:
    """PrusaSlicer settings for printing a mold with ``profile``: layer height, perimeters, infill,
    no supports (the parts are oriented to need none) and no brim-free surprises: README "3MF"."""
    return {
        "layer_height": f"{profile.layer_height_mm:g}",
        "first_layer_height": f"{profile.layer_height_mm:g}",
        "perimeters": str(profile.perimeters),
        "top_solid_layers": "5",
        "bottom_solid_layers": "4",
        "fill_density": f"{profile.infill_percent}%",
        "support_material": "0",
        "support_material_auto": "0",
    }


def mold_part(design: Design, part: MoldPart, profile: ProcessProfile | None = None) -> Part:
    """The export-layer :class:`Part` of a mold part: its mesh in print pose; the expected volume
    is the solid's own (the file round trip is what is checked here; the molds' geometry is
    checked by :mod:`sponge_fab.casting.checks`). With ``profile``, its 3MF carries the print
    settings (:func:`print_settings`)."""
    solid = part.print_solid()
    return Part(
        name=f"{design.name}_{part.name}",
        role=MOLD_ROLE,
        mesh=to_trimesh(solid),
        expected_volume_mm3=solid.volume(),
        label=part.name,
        print_settings=print_settings(profile) if profile is not None else {},
    )


def _matrix(m: Any) -> list[list[float]]:
    return [[round(float(v), 9) + 0.0 for v in row] for row in m]


def part_entry(part: MoldPart, profile: ProcessProfile) -> dict[str, Any]:
    """The casting keys of a mold part's manifest entry."""
    return {
        "pour": part.pour,
        "cast_transform": _matrix(part.cast_transform),
        "print_transform": _matrix(part.print_transform),
        "pull_direction": [float(v) for v in part.pull],
        "demold_order": part.order,
        "description": part.description,
        "print_size_mm": [round(v, 3) for v in part.print_size_mm()],
        "bed_mm": [float(v) for v in profile.bed_mm],
    }


def pour_entries(design: Design, molds: MoldSet) -> list[dict[str, Any]]:
    """Each pour: region, volumes (mm^3), elastomer to mix (mL, g) and which way is up."""
    out = []
    for pour in molds.pours:
        amounts = plan.mix(pour, design, molds.profile)
        out.append(
            {
                "name": pour.name,
                "region": pour.region,
                "volume_mm3": pour.nominal_volume_mm3,
                "cast_volume_mm3": pour.cast.volume() if pour.cast is not None else None,
                "sprue_mm3": pour.sprue_mm3,
                "mold_parts": [p.name for p in molds.parts_of(pour.mold_of)],
                "up_direction": [float(v) for v in pour.up],
                "density_g_cm3": design.material.density_g_cm3,
                **amounts,
            }
        )
    return out


def casting_section(design: Design, molds: MoldSet, checks: list[Check]) -> dict[str, Any]:
    """The manifest's ``casting`` section."""
    return {
        "strategy": molds.strategy,
        "process": molds.profile.name,
        "pours": pour_entries(design, molds),
        "steps": plan.steps(design, molds),
        "checks": [c.as_dict() for c in checks],
        "checks_summary": summary(checks),
        "text": CASTING_TEXT,
    }


def write_molds(
    design: Design, out_dir: Path, manifest: Manifest, molds: MoldSet, checks: list[Check]
) -> None:
    """Write every mold part and casting.md into ``out_dir`` (an open output folder) and add
    them to ``manifest`` (not written)."""
    for part in molds.parts:
        record = write_part(mold_part(design, part, molds.profile), out_dir, manifest.metadata, MOLD_FORMATS)
        manifest.add_part(replace(record, extra=part_entry(part, molds.profile)))
    manifest.add_section("casting", casting_section(design, molds, checks))
    (Path(out_dir) / CASTING_TEXT).write_text(casting_text(design, molds, checks))


def export_molds(
    design: Design,
    out: Path,
    process: str | None = None,
    strategy: str = DEFAULT_STRATEGY,
    body_formats: Sequence[str] = DEFAULT_FORMATS,
    run_checks: bool = True,
) -> tuple[Manifest, MoldSet, list[Check]]:
    """Build and check the molds of ``design`` and write body, molds, casting.md and
    manifest.json into ``out`` atomically. Raises :class:`StageError` (nothing written) if any
    check fails, :class:`DesignError` if the design cannot be molded (e.g. a part is too large
    for the bed). Returns the manifest, the mold set and the check results."""
    check_output_dir(out)  # refuse a folder we may not replace before the work
    molds = build_molds(design, process, strategy)
    checks = run_all(design, molds) if run_checks else []
    require_passed(design, checks)
    manifest = Manifest.for_design(design)
    with atomic_output_dir(out) as tmp:
        write_body(design, tmp, manifest, body_formats)
        write_molds(design, tmp, manifest, molds, checks)
        manifest.write(tmp)
    return manifest, molds, checks
