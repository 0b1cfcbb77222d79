"""Binary STL and 3MF: writers (with the design's metadata) and readers for the round-trip checks.

3MF is written by hand (a zip of three XML files) because its metadata is ours: the model carries
``Title`` (design name), ``Designer``, ``Description``, ``Application`` and the namespaced
``sf:role``, ``sf:design`` and ``sf:cells`` (per-cell data as JSON). Zip entries have a fixed date
so the same design gives byte-identical files.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import trimesh
from trimesh.exchange.stl import export_stl

from sponge_fab import __version__
from sponge_fab.errors import StageError
from sponge_fab.export.part import Metadata, Part

SF_NAMESPACE = "https://sponge-fab.org/3mf/2026"
_CORE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
_ZIP_DATE = (2000, 1, 1, 0, 0, 0)
_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>\n"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>\n"
)


def write_stl(part: Part, path: Path, meta: Metadata) -> None:
    """Binary STL (float32, mm); the 80-byte header names the tool, the design and the role."""
    data = bytearray(export_stl(part.mesh))
    header = f"sponge-fab {__version__} {meta.design_name} {part.role}".encode("ascii", "replace")[:80]
    data[:80] = header.ljust(80, b" ")
    path.write_bytes(bytes(data))


def write_3mf(part: Part, path: Path, meta: Metadata) -> None:
    """3MF (core spec, unit mm) of ``part.mesh`` with the metadata listed in the module doc."""
    model = _model_xml(part, meta)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=6) as zf:
        for name, text in (("[Content_Types].xml", _CONTENT_TYPES), ("_rels/.rels", _RELS),
                           ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, text)


def _model_xml(part: Part, meta: Metadata) -> str:
    entries = [
        ("Title", meta.design_name),
        ("Designer", "sponge-fab"),
        ("Description", meta.description or f"{part.role} of {meta.design_name}"),
        ("Application", f"sponge-fab {__version__}"),
        ("sf:role", part.role),
        ("sf:design", meta.design_name),
        ("sf:cells", meta.cells_json()),
    ]
    metadata = "".join(
        f'<metadata name="{name}" preserve="1">{escape(value)}</metadata>\n' for name, value in entries
    )
    verts = np.asarray(part.mesh.vertices, dtype=np.float64)
    faces = np.asarray(part.mesh.faces, dtype=np.int64)
    # one %-format over the whole array runs in C, several times faster than a loop of f-strings
    vert_xml = ('<vertex x="%.6f" y="%.6f" z="%.6f"/>' * len(verts)) % tuple(verts.ravel().tolist())
    tri_xml = ('<triangle v1="%d" v2="%d" v3="%d"/>' * len(faces)) % tuple(faces.ravel().tolist())
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{_CORE}" xmlns:sf="{SF_NAMESPACE}">\n'
        f"{metadata}"
        f'<resources><object id="1" type="model" name={quoteattr(part.name)}>'
        f"<mesh><vertices>{vert_xml}</vertices><triangles>{tri_xml}</triangles></mesh>"
        "</object></resources>\n"
        '<build><item objectid="1"/></build>\n'
        "</model>\n"
    )


def read_mesh(path: Path) -> trimesh.Trimesh:
    """Load an STL or 3MF file back as one mesh (mm), all its objects concatenated."""
    loaded = trimesh.load(str(path), force="mesh")
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise StageError(f"{path}: no triangles could be read back")
    return loaded


def read_3mf_metadata(path: Path) -> dict[str, str]:
    """The model-level ``<metadata name=...>`` entries of a 3MF file."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read("3D/3dmodel.model"))
    return {el.get("name"): el.text or "" for el in root.findall(f"{{{_CORE}}}metadata")}
