"""Z-buffered pictures of triangle meshes, rendered off screen with VTK.

Matplotlib's 3-D axes sort whole triangles by depth, which leaves dark streaks across flat faces
of a triangle soup; VTK rasterises with a real depth buffer. :func:`render` returns the image and
a function that projects model points (mm) to image pixels, so labels can be drawn on top with
matplotlib at print quality.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 - registers the OpenGL back end
from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkObject, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkFiltersCore import vtkPolyDataNormals
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkWindowToImageFilter,
)

vtkObject.GlobalWarningDisplayOff()  # VTK warns on stderr when it probes for an X display


class TriangleMesh(Protocol):
    """What :func:`render` reads of a mesh: a ``trimesh.Trimesh`` or :class:`Triangles`."""

    @property
    def vertices(self) -> np.ndarray: ...

    @property
    def faces(self) -> np.ndarray: ...

    @property
    def bounds(self) -> np.ndarray: ...


@dataclass(frozen=True)
class Triangles:
    """A bare triangle mesh (vertices (n, 3) in mm, faces (m, 3)): what the FE pictures draw,
    without importing trimesh (0.8 s of a ``validate`` run)."""

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def bounds(self) -> np.ndarray:
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])


@dataclass(frozen=True)
class Shape:
    """One mesh to draw: RGB colour (0-1) or per-vertex ``scalars`` in 0-1 through ``cmap``."""

    mesh: TriangleMesh
    color: tuple[float, float, float] = (0.88, 0.54, 0.24)
    opacity: float = 1.0
    scalars: np.ndarray | None = None
    cmap: str = "viridis"


def _polydata(mesh: TriangleMesh) -> vtkPolyData:
    pts = vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(mesh.vertices, dtype=np.float64), deep=True))
    faces = np.asarray(mesh.faces, dtype=np.int64)
    conn = np.hstack([np.full((len(faces), 1), 3, dtype=np.int64), faces]).ravel()
    cells = vtkCellArray()
    cells.ImportLegacyFormat(numpy_to_vtkIdTypeArray(conn, deep=True))
    poly = vtkPolyData()
    poly.SetPoints(pts)
    poly.SetPolys(cells)
    return poly


def _window():
    for name in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow"):
        cls = getattr(vtkmodules.vtkRenderingOpenGL2, name, None)
        if cls is not None:
            try:
                win = cls()
                win.SetOffScreenRendering(1)
                return win
            except Exception:  # noqa: BLE001, S112 - try the next off-screen back end
                continue
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    return win


def _actor(shape: Shape) -> vtkActor:
    normals = vtkPolyDataNormals()
    normals.SetInputData(_polydata(shape.mesh))
    normals.SetFeatureAngle(35.0)  # flat faces stay flat, curved walls are smooth
    normals.SplittingOn()
    mapper = vtkPolyDataMapper()
    if shape.scalars is not None:
        import matplotlib

        lut_colors = matplotlib.colormaps[shape.cmap](np.linspace(0, 1, 256))
        from vtkmodules.vtkCommonCore import vtkLookupTable

        lut = vtkLookupTable()
        lut.SetNumberOfTableValues(256)
        for i, c in enumerate(lut_colors):
            lut.SetTableValue(i, *c)
        lut.SetRange(0.0, 1.0)
        lut.Build()
        poly = normals.GetInputDataObject(0, 0)
        poly.GetPointData().SetScalars(numpy_to_vtk(np.asarray(shape.scalars, dtype=np.float64), deep=True))
        mapper.SetLookupTable(lut)
        mapper.SetScalarRange(0.0, 1.0)
        mapper.ScalarVisibilityOn()
    else:
        mapper.ScalarVisibilityOff()
    mapper.SetInputConnection(normals.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetColor(*shape.color)
    prop.SetOpacity(shape.opacity)
    prop.SetAmbient(0.25)
    prop.SetDiffuse(0.75)
    prop.SetSpecular(0.15)
    prop.SetSpecularPower(20)
    return actor


def render(
    shapes: Sequence[Shape],
    elev: float,
    azim: float,
    size: tuple[int, int] = (1400, 1000),
) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
    """Render ``shapes`` seen from elevation ``elev`` and azimuth ``azim`` (degrees, the
    matplotlib convention: azimuth about +z from +x, z up), orthographic, fitted to the image.

    Returns the RGB image (uint8, rows top to bottom) and ``project(points_mm) -> pixels`` giving
    (column, row) image coordinates of model points.
    """
    ren = vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    for s in shapes:
        ren.AddActor(_actor(s))
    win = _window()
    win.SetMultiSamples(8)
    win.AddRenderer(ren)
    win.SetSize(*size)
    lo = np.min([s.mesh.bounds[0] for s in shapes], axis=0)
    hi = np.max([s.mesh.bounds[1] for s in shapes], axis=0)
    centre = 0.5 * (lo + hi)
    e, a = np.radians(elev), np.radians(azim)
    direction = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    cam.SetFocalPoint(*centre)
    cam.SetPosition(*(centre + direction * 10 * np.linalg.norm(hi - lo)))
    cam.SetViewUp(0, 0, 1)
    ren.ResetCamera()
    cam.SetParallelScale(cam.GetParallelScale() * 0.78)  # ResetCamera fits a sphere; use the box
    ren.ResetCameraClippingRange()
    win.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    img = grab.GetOutput()
    w, h, _ = img.GetDimensions()
    rgb = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[::-1].copy()

    # world -> normalised device coordinates, taken before the window is released
    ndc = vtk_matrix(cam.GetCompositeProjectionTransformMatrix(w / h, -1, 1))
    win.Finalize()

    def project(points: np.ndarray) -> np.ndarray:
        p = np.c_[np.atleast_2d(points), np.ones(len(np.atleast_2d(points)))] @ ndc.T
        xy = p[:, :2] / p[:, 3:4]
        return np.c_[(xy[:, 0] + 1) * 0.5 * w, (1 - xy[:, 1]) * 0.5 * h]

    return rgb, project


def vtk_matrix(m) -> np.ndarray:
    """A ``vtkMatrix4x4`` as a numpy array."""
    return np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])


def crop(image: np.ndarray, pad: int = 12) -> tuple[np.ndarray, tuple[int, int]]:
    """``image`` cropped to its non-white content plus ``pad`` pixels; returns it and the
    (column, row) offset of the crop, to shift projected points by."""
    ink = np.any(image < 250, axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if len(rows) == 0:
        return image, (0, 0)
    r0, r1 = max(rows[0] - pad, 0), min(rows[-1] + pad + 1, image.shape[0])
    c0, c1 = max(cols[0] - pad, 0), min(cols[-1] + pad + 1, image.shape[1])
    return image[r0:r1, c0:c1], (c0, r0)
