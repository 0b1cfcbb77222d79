"""The body stage end to end: design -> checked body part -> files + manifest in one folder."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sponge_fab.design import Design
from sponge_fab.export.atomic import atomic_output_dir
from sponge_fab.export.manifest import Manifest
from sponge_fab.export.part import CellData, Part
from sponge_fab.export.writers import DEFAULT_FORMATS, write_part
from sponge_fab.geometry import body_mesh, body_solid, body_volume_mm3, face_names

BODY_ROLE = "body"


def body_part(design: Design, with_solid: bool = True) -> Part:
    """The body of ``design`` as a :class:`Part` named ``<design>_body``: its mesh, its exact
    solid with named faces (unless ``with_solid`` is False), and its closed-form volume."""
    solid = body_solid(design) if with_solid else None
    return Part(
        name=f"{design.name}_body",
        role=BODY_ROLE,
        mesh=body_mesh(design),
        expected_volume_mm3=body_volume_mm3(design),
        solid=solid,
        face_names=face_names(design, solid) if solid is not None else {},
        shells=1,  # the bore joins the cavity's surface to the outer one
        label="body",
    )


def write_body(
    design: Design, out_dir: Path, manifest: Manifest, formats: Sequence[str] = DEFAULT_FORMATS
) -> None:
    """Build, check and write the body into ``out_dir`` (an already open output folder) and list
    it in ``manifest`` (the manifest itself is not written)."""
    part = body_part(design, with_solid="step" in formats)
    manifest.add_part(write_part(part, out_dir, manifest.metadata, formats))


def export_body(
    design: Design, out: Path, cell_data: CellData | None = None, formats: Sequence[str] = DEFAULT_FORMATS
) -> Manifest:
    """Write the body of ``design`` (STL, STEP, 3MF) and ``manifest.json`` into ``out``,
    atomically: on any failure an earlier ``out`` is left untouched. Returns the manifest."""
    manifest = Manifest.for_design(design, cell_data)
    with atomic_output_dir(out) as tmp:
        write_body(design, tmp, manifest, formats)
        manifest.write(tmp)
    return manifest
