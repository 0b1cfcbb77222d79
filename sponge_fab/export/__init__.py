"""Export stage: one table of file writers (STL, STEP, 3MF), volume checks, the manifest, and the
all-or-nothing output folder.

Typical use by a stage (see :func:`~sponge_fab.export.body.export_body`)::

    manifest = Manifest.for_design(design, cell_data)
    with atomic_output_dir(out) as tmp:
        manifest.add_part(write_part(part, tmp, manifest.metadata))
        manifest.write(tmp)
"""

from sponge_fab.export.atomic import MANIFEST_NAME, atomic_output_dir, check_output_dir
from sponge_fab.export.body import BODY_ROLE, body_part, export_body, write_body
from sponge_fab.export.checks import VOLUME_REL_TOL, VolumeCheck, check_mesh, check_solid
from sponge_fab.export.manifest import Manifest, read_manifest
from sponge_fab.export.mesh_formats import read_3mf_metadata, read_mesh
from sponge_fab.export.part import CellData, Metadata, Part, predictions_cell_data
from sponge_fab.export.step import read_step, read_step_cells, read_step_face_names
from sponge_fab.export.writers import DEFAULT_FORMATS, FORMATS, PartRecord, sha256_file, write_part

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
