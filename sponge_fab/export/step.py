"""STEP (AP214) writer and reader, through OCC's XCAF document so names survive.

What goes in: the part as one product named after it (``gripper4x2_body``); the faces listed in
``Part.face_names`` as named faces (``ADVANCED_FACE('pore_r0_c1', ...)``); the design name and one
line per cell (``cell(0,1) h_mm=1.5 ...``) in the header's FILE_DESCRIPTION; the design name in
FILE_NAME. The header time stamp is fixed so the same design gives the same file.
"""

from __future__ import annotations

import unicodedata
from pathlib import Path

import cadquery as cq
from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_HArray1OfHAsciiString, Interface_Static
from OCP.STEPCAFControl import STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader
from OCP.TCollection import TCollection_ExtendedString, TCollection_HAsciiString
from OCP.TDataStd import TDataStd_Name
from OCP.TDocStd import TDocStd_Document
from OCP.XCAFApp import XCAFApp_Application
from OCP.XCAFDoc import XCAFDoc_DocumentTool
from OCP.XSControl import XSControl_WorkSession

from sponge_fab import __version__
from sponge_fab.errors import StageError
from sponge_fab.export.part import Metadata, Part

SCHEMA = "AP214IS"
FIXED_TIME_STAMP = "2000-01-01T00:00:00"


def write_step(part: Part, path: Path, meta: Metadata) -> None:
    """Write ``part.solid`` to ``path`` as AP214 STEP with names and metadata (see module doc)."""
    if part.solid is None:
        raise StageError(f"{part.name}: no exact solid to write as STEP")
    app = XCAFApp_Application.GetApplication_s()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    app.InitDocument(doc)
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    label = shapes.AddShape(part.solid.wrapped, False)
    TDataStd_Name.Set_s(label, TCollection_ExtendedString(part.name))
    for name, faces in part.face_names.items():
        for face in faces:
            sub = shapes.AddSubShape(label, face.wrapped)
            if not sub.IsNull():
                TDataStd_Name.Set_s(sub, TCollection_ExtendedString(name))

    writer = STEPCAFControl_Writer(XSControl_WorkSession(), False)
    # the translator's settings are process-global statics: set them for every file
    Interface_Static.SetCVal_s("write.step.schema", SCHEMA)
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    Interface_Static.SetCVal_s("xstep.cascade.unit", "MM")
    Interface_Static.SetIVal_s("write.stepcaf.subshapes.name", 1)
    writer.SetNameMode(True)
    if not writer.Transfer(doc, STEPControl_AsIs):
        raise StageError(f"{part.name}: the STEP translator refused the solid")
    header = APIHeaderSection_MakeHeader(writer.ChangeWriter().Model())
    header.SetName(TCollection_HAsciiString(path.name))
    header.SetTimeStamp(TCollection_HAsciiString(FIXED_TIME_STAMP))
    header.SetOriginatingSystem(TCollection_HAsciiString(f"sponge-fab {__version__}"))
    header.SetPreprocessorVersion(TCollection_HAsciiString("Open CASCADE via CadQuery"))
    header.SetAuthorValue(1, TCollection_HAsciiString("sponge-fab"))
    header.SetOrganizationValue(1, TCollection_HAsciiString(""))
    lines = [f"sponge-fab {part.role} of design {meta.design_name}: {meta.description}".strip()]
    lines += meta.cell_lines()
    header.SetDescription(_ascii_array(lines))
    if writer.Write(str(path)) != IFSelect_RetDone:
        raise StageError(f"{path}: cannot write the STEP file")


def _ascii_array(lines: list[str]) -> Interface_HArray1OfHAsciiString:
    arr = Interface_HArray1OfHAsciiString(1, len(lines))
    for k, line in enumerate(lines, start=1):
        arr.SetValue(k, TCollection_HAsciiString(_ascii(line)))
    return arr


def _ascii(text: str) -> str:
    """Header strings must be plain ASCII without quotes: accents dropped, others become '?'."""
    bare = "".join(c for c in unicodedata.normalize("NFKD", text) if not unicodedata.combining(c))
    return bare.encode("ascii", "replace").decode("ascii").replace("'", "")


def read_step(path: Path) -> cq.Shape:
    """Read a STEP file back as one CadQuery shape (mm). Raises :class:`StageError` if OCC
    cannot read it."""
    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise StageError(f"{path}: OCC cannot read this STEP file")
    reader.TransferRoots()
    return cq.Shape.cast(reader.OneShape())
