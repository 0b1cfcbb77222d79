"""Export stage: one table of file writers (STL, STEP, 3MF), volume checks, the manifest, and the
all-or-nothing output folder.

Typical use by a stage (see :func:`~sponge_fab.export.body.export_body`)::

    manifest = Manifest.for_design(design, cell_data)
    with atomic_output_dir(out) as tmp:
        manifest.add_part(write_part(part, tmp, manifest.metadata))
        manifest.write(tmp)

The names below load on first use (PEP 562), so that :mod:`sponge_fab.export.atomic` (the output
folder's rules, which every command checks before any work) imports without the CAD kernel.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sponge_fab._lazy import lazy_getattr

if TYPE_CHECKING:
    from sponge_fab.export.atomic import MANIFEST_NAME, atomic_output_dir, check_output_dir
    from sponge_fab.export.body import BODY_ROLE, body_part, export_body, write_body
    from sponge_fab.export.checks import VOLUME_REL_TOL, VolumeCheck, check_mesh, check_solid
    from sponge_fab.export.manifest import Manifest, read_manifest
    from sponge_fab.export.mesh_formats import read_3mf_metadata, read_mesh
    from sponge_fab.export.part import CellData, Metadata, Part, predictions_cell_data
    from sponge_fab.export.step import read_step, read_step_cells, read_step_face_names
    from sponge_fab.export.writers import DEFAULT_FORMATS, FORMATS, PartRecord, sha256_file, write_part

_LAZY = {
    "BODY_ROLE": "sponge_fab.export.body",
    "CellData": "sponge_fab.export.part",
    "DEFAULT_FORMATS": "sponge_fab.export.writers",
    "FORMATS": "sponge_fab.export.writers",
    "MANIFEST_NAME": "sponge_fab.export.atomic",
    "Manifest": "sponge_fab.export.manifest",
    "Metadata": "sponge_fab.export.part",
    "Part": "sponge_fab.export.part",
    "PartRecord": "sponge_fab.export.writers",
    "VOLUME_REL_TOL": "sponge_fab.export.checks",
    "VolumeCheck": "sponge_fab.export.checks",
    "atomic_output_dir": "sponge_fab.export.atomic",
    "body_part": "sponge_fab.export.body",
    "check_mesh": "sponge_fab.export.checks",
    "check_output_dir": "sponge_fab.export.atomic",
    "check_solid": "sponge_fab.export.checks",
    "export_body": "sponge_fab.export.body",
    "predictions_cell_data": "sponge_fab.export.part",
    "read_3mf_metadata": "sponge_fab.export.mesh_formats",
    "read_manifest": "sponge_fab.export.manifest",
    "read_mesh": "sponge_fab.export.mesh_formats",
    "read_step": "sponge_fab.export.step",
    "read_step_cells": "sponge_fab.export.step",
    "read_step_face_names": "sponge_fab.export.step",
    "sha256_file": "sponge_fab.export.writers",
    "write_body": "sponge_fab.export.body",
    "write_part": "sponge_fab.export.writers",
}


__getattr__ = lazy_getattr(__name__, _LAZY)


__all__ = [
    "BODY_ROLE",
    "DEFAULT_FORMATS",
    "FORMATS",
    "MANIFEST_NAME",
    "VOLUME_REL_TOL",
    "CellData",
    "Manifest",
    "Metadata",
    "Part",
    "PartRecord",
    "VolumeCheck",
    "atomic_output_dir",
    "body_part",
    "check_mesh",
    "check_output_dir",
    "check_solid",
    "export_body",
    "predictions_cell_data",
    "read_3mf_metadata",
    "read_manifest",
    "read_mesh",
    "read_step",
    "read_step_cells",
    "read_step_face_names",
    "sha256_file",
    "write_body",
    "write_part",
]
