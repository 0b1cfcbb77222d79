"""STEP (AP214) writer and reader, through OCC's XCAF document so names survive.

What goes in: the part as one product named after it (``gripper4x2_body``); the faces listed in
``Part.face_names`` as named faces (``ADVANCED_FACE('pore_r0_c1', ...)``); in the header's
FILE_DESCRIPTION, first ``sponge-fab <role> of design <name>: <description>``, then one string per
cell holding that cell's record as compact JSON with sorted keys, exactly the records of the 3MF's
``sf:cells`` and the manifest's ``cells`` (``{"col":1,"h_mm":1.5,"n_analytical":2,...,"row":0}``;
:func:`read_step_cells` reads them back); the file name in FILE_NAME. The header time stamp is
fixed so the same design gives the same file.
"""

from __future__ import annotations

import json
import re
import unicodedata
from pathlib import Path
from typing import Any

import cadquery as cq
from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_HArray1OfHAsciiString, Interface_Static
from OCP.STEPCAFControl import STEPCAFControl_Reader, STEPCAFControl_Writer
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
    lines += meta.cell_json_lines()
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


def read_step_cells(path: Path) -> list[dict[str, Any]]:
    """The per-cell records of a sponge-fab STEP file's FILE_DESCRIPTION (see the module doc).
    Writers wrap long strings over lines; ISO 10303-21 says the line breaks are not part of the
    string, so they are dropped before the JSON is parsed."""
    text = Path(path).read_text(errors="replace")
    header = text[text.index("FILE_DESCRIPTION") : text.index("FILE_NAME")]
    strings = [re.sub(r"[\r\n]", "", s).replace("''", "'") for s in re.findall(r"'((?:[^']|'')*)'", header)]
    return [json.loads(s) for s in strings if s.startswith("{")]


def read_step_face_names(path: Path) -> dict[str, list[cq.Face]]:
    """The named faces of a STEP file, ``{"pore_r0_c1": [face], "outside": [...], ...}``, read
    through OCC's STEPCAF reader with sub-shape names on (the same code as README "STEP face
    names"; gmsh's and FreeCAD's importers do not read face names)."""
    from OCP.TDF import TDF_LabelSequence
    from OCP.XCAFApp import XCAFApp_Application

    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    XCAFApp_Application.GetApplication_s().InitDocument(doc)
    reader = STEPCAFControl_Reader()
    # set after the reader exists: creating it resets the translator's statics
    Interface_Static.SetIVal_s("read.stepcaf.subshapes.name", 1)
    reader.SetNameMode(True)
    if reader.ReadFile(str(path)) != IFSelect_RetDone or not reader.Transfer(doc):
        raise StageError(f"{path}: OCC cannot read this STEP file")
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    free = TDF_LabelSequence()
    tool.GetFreeShapes(free)
    names: dict[str, list[cq.Face]] = {}
    for i in range(1, free.Length() + 1):
        subs = TDF_LabelSequence()
        tool.GetSubShapes_s(free.Value(i), subs)
        for k in range(1, subs.Length() + 1):
            name = TDataStd_Name()
            if subs.Value(k).FindAttribute(TDataStd_Name.GetID_s(), name):
                face = cq.Face(tool.GetShape_s(subs.Value(k)))
                names.setdefault(name.Get().ToExtString(), []).append(face)
    return names


def read_step(path: Path) -> cq.Shape:
    """Read a STEP file back as one CadQuery shape (mm). Raises :class:`StageError` if OCC
    cannot read it."""
    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise StageError(f"{path}: OCC cannot read this STEP file")
    reader.TransferRoots()
    return cq.Shape.cast(reader.OneShape())
