"""Files of the FE validation: mode shapes (VTU), a picture of mode 1 (PNG), the mesh-convergence
figure (PNG) and the result (JSON). Files are written to a temporary name and renamed, so a failed
run never leaves a half-written file nor destroys an earlier good one.

Mode shapes for ParaView and meshio: ``fe_modes.vtu`` holds every mode as point data named
``mode_01_0.9123kPa``, ``mode_02_...`` (zero-padded so they sort), each scaled to max |u| = 1 at
the vertices; cell data ``region`` (integer id) and ``thickness_mm``; field data naming each region
``{"cyl_0_0": [id, 2], "plate_top": [id, 2], ...}`` (meshio's convention for named groups, as in
gmsh files) and per mode ``mode_01_pcr_kpa``, ``mode_01_n`` and ``mode_01_pattern_<pattern>`` (value
1). ``fe_modes.pvd`` is a collection of ``fe_modes/mode_01.vtu``, ... (one mode each, point data
``u``) with the mode number as time step, so ParaView's time slider steps through the modes.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from xml.sax.saxutils import quoteattr

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import ngsolve as ngs  # noqa: E402
import numpy as np  # noqa: E402

from sponge_fab.errors import StageError  # noqa: E402
from sponge_fab.solve.model import ModelRun  # noqa: E402
from sponge_fab.solve.result import FEResult  # noqa: E402


def mode_name(k: int, pcr_kpa: float) -> str:
    """Point-data name of mode ``k`` (0-based): ``mode_01_0.9123kPa`` (zero-padded, so they sort)."""
    return f"mode_{k + 1:02d}_{pcr_kpa:.4f}kPa"


def unit_mode(run: ModelRun, k: int) -> np.ndarray:
    """Vertex displacement (nv, 3) of mode ``k`` scaled so that max |u| (the vector's length) is 1."""
    disp = run.vertex_modes(k)
    return disp / (float(np.linalg.norm(disp, axis=1).max()) or 1.0)


def to_meshio(run: ModelRun, n_modes: int | None = None, result: FEResult | None = None) -> meshio.Mesh:
    """The surface mesh (linear triangles at the vertices) with region ids, thickness and the
    first ``n_modes`` mode shapes (max |u| = 1) as point data; region names and, with ``result``,
    each mode's pcr, n and pattern as field data (module doc)."""
    tris, region, thick = _triangles(run)
    point_data = {}
    field_data: dict[str, np.ndarray] = {
        name: np.array([idx, 2])
        for idx, name in enumerate(run.shell.mesh.GetBoundaries())
        if idx in set(region.tolist())
    }
    for k in range(min(n_modes or len(run.modes), len(run.modes))):
        pcr = run.pcr_mpa[k] * 1000.0
        point_data[mode_name(k, pcr)] = unit_mode(run, k)
        field_data[f"mode_{k + 1:02d}_pcr_kpa"] = np.array([pcr])
        if result is not None and k < len(result.modes):
            m = result.modes[k]
            field_data[f"mode_{k + 1:02d}_n"] = np.array([m.n])
            field_data[f"mode_{k + 1:02d}_pattern_{m.pattern}"] = np.array([1])
    return meshio.Mesh(
        run.points,
        [("triangle", tris)],
        point_data=point_data,
        cell_data={"region": [region], "thickness_mm": [thick]},
        field_data=field_data,
    )


def write_vtu(path: Path, mesh: meshio.Mesh) -> None:
    """``mesh`` as VTU with its field data: meshio (5.3) writes points, cells, point and cell data
    but drops field data, so the ``<FieldData>`` block (ASCII arrays, read by ParaView and by
    ``meshio.read``) is put in before the first ``<Piece>``."""
    meshio.write(path, mesh, file_format="vtu")
    if not mesh.field_data:
        return
    arrays = []
    for name, values in mesh.field_data.items():
        arr = np.asarray(values).ravel()
        kind, fmt = ("Float64", "{:.17g}") if arr.dtype.kind == "f" else ("Int64", "{:d}")
        text = " ".join(fmt.format(v.item()) for v in arr)
        arrays.append(
            f'<DataArray type="{kind}" Name={quoteattr(name)} NumberOfTuples="{arr.size}" '
            f'format="ascii">{text}</DataArray>'
        )
    xml = path.read_text()
    at = xml.index("<Piece")
    path.write_text(xml[:at] + "<FieldData>\n" + "\n".join(arrays) + "\n</FieldData>\n" + xml[at:])


def write_mode_series(run: ModelRun, result: FEResult, pvd: Path) -> list[Path]:
    """``pvd`` (a ParaView collection) and one VTU per mode beside it in ``<pvd stem>/``, each with
    point data ``u`` (max |u| = 1), the regions, and the mode's field data; time step = mode number.
    Returns the paths written (the VTU files first)."""
    tris, region, thick = _triangles(run)
    folder = pvd.parent / pvd.stem
    paths: list[Path] = []
    entries: list[str] = []
    for k in range(len(run.modes)):
        one = to_meshio(run, n_modes=k + 1, result=result)
        fields = {
            n: v
            for n, v in one.field_data.items()
            if not n.startswith("mode_") or n.startswith(f"mode_{k + 1:02d}_")
        }
        mesh = meshio.Mesh(
            run.points,
            [("triangle", tris)],
            point_data={"u": unit_mode(run, k)},
            cell_data={"region": [region], "thickness_mm": [thick]},
            field_data=fields,
        )
        path = folder / f"mode_{k + 1:02d}.vtu"
        _atomic(path, partial(write_vtu, mesh=mesh))
        paths.append(path)
        entries.append(f'    <DataSet timestep="{k + 1}" part="0" file="{folder.name}/{path.name}"/>')
    text = (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries)
        + "\n  </Collection>\n</VTKFile>\n"
    )
    _atomic(pvd, lambda p: p.write_text(text))
    return [*paths, pvd]


def _triangles(run: ModelRun):
    """The surface triangles (vertex numbers), their region numbers and thicknesses (mm), read
    once per run (the mode series asks for them once per mode)."""
    cached = run.cache.get("triangles")
    if cached is None:
        cached = run.cache["triangles"] = _read_triangles(run)
    return cached


def _read_triangles(run: ModelRun):
    mesh = run.shell.mesh
    names = mesh.GetBoundaries()
    thickness = run.shell.thickness_mm
    tris, region, thick = [], [], []
    for el in mesh.Elements(ngs.BND):
        tris.append([v.nr for v in el.vertices])
        region.append(el.index)
        thick.append(thickness[names[el.index]])
    return np.array(tris), np.array(region), np.array(thick)


def _atomic(path: Path, write: Callable[[Path], object]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file normal permissions
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cylinder_surface(run: ModelRun) -> tuple[np.ndarray, np.ndarray]:
    """The points (mm) and the triangles of the cylinder walls only (plates left out, so the
    mode shapes can be seen from outside)."""
    tris, region, _ = _triangles(run)
    names = run.shell.mesh.GetBoundaries()
    cyl = np.array([names[r].startswith("cyl_") for r in region])
    return run.points, tris[cyl]


def plot_mode(run: ModelRun, result: FEResult, path: Path, k: int = 0) -> None:
    """Mode ``k``: deformed cylinders in 3D (depth-buffered, plates hidden) above the mid-height
    sections seen from above, both coloured by displacement magnitude."""
    from sponge_fab.geometry.render import Shape, Triangles, crop, render

    _, cyl_tris = cylinder_surface(run)
    disp = run.vertex_modes(k)
    scale = 0.25 * radius(run)  # largest displacement drawn as a quarter of the radius
    pts = run.points + scale * disp
    mag = np.linalg.norm(disp, axis=1)
    mag = mag / (mag.max() or 1.0)
    mesh = Triangles(pts, cyl_tris)
    image, _ = render([Shape(mesh, scalars=mag)], elev=32, azim=-60, size=(1500, 1000))
    image, _ = crop(image)
    r = radius(run)
    lo, hi = run.points.min(axis=0) - 0.3 * r, run.points.max(axis=0) + 0.3 * r
    # lay the figure out in inches: title, 3-D picture, sections, horizontal colour bar
    width, t_h, gap, cb_h = 7.0, 0.62, 0.42, 0.75
    img_aspect = image.shape[1] / image.shape[0]
    w3 = min(width - 0.4, 3.6 * img_aspect)
    h3 = w3 / img_aspect
    sec_aspect = (hi[1] - lo[1]) / (hi[0] - lo[0])
    ws = min(width - 1.3, 3.4 / sec_aspect)
    hs = ws * sec_aspect
    total = t_h + h3 + gap + hs + 0.8 + cb_h  # 0.8 in: the section panel's ticks and x label
    fig = plt.figure(figsize=(width, total), dpi=150)

    def box(x_in: float, y_top_in: float, w_in: float, h_in: float):
        return (x_in / width, 1 - (y_top_in + h_in) / total, w_in / width, h_in / total)

    ax = fig.add_axes(box(0.5 * (width - w3), t_h + 0.22, w3, h3))
    ax.imshow(image, interpolation="lanczos")
    ax.set_axis_off()
    ax.set_title(
        f"cylinders, deformed (plates hidden; largest displacement drawn as {scale:.1f} mm)", fontsize=9
    )
    ax2 = fig.add_axes(box(0.5 * (width - ws) + 0.25, t_h + h3 + gap + 0.22, ws, hs))
    ax2.set_xlim(lo[0], hi[0])
    ax2.set_ylim(lo[1], hi[1])
    z_mid = 0.5 * (run.shell.surface.z_bottom + run.shell.surface.z_top)
    band = 0.04 * (run.shell.surface.z_top - run.shell.surface.z_bottom)
    sc = None
    for _, _, cx, cy, mask in run.cells:
        sel = mask & (np.abs(run.points[:, 2] - z_mid) < band)
        p0, p1 = run.points[sel], pts[sel]
        order = np.argsort(np.arctan2(p0[:, 1] - cy, p0[:, 0] - cx))
        ax2.plot(*np.vstack([p0[order], p0[order][:1]])[:, :2].T, color="0.7", lw=0.8)
        ax2.plot(*np.vstack([p1[order], p1[order][:1]])[:, :2].T, color="0.35", lw=0.5)
        sc = ax2.scatter(
            p1[order, 0], p1[order, 1], c=mag[sel][order], s=7, cmap="viridis", vmin=0, vmax=1, zorder=3
        )
    ax2.set_aspect("equal")
    ax2.set_xlabel("x (mm)")
    ax2.set_ylabel("y (mm)")
    ax2.set_title("mid-height sections seen from above (grey: undeformed)", fontsize=9)
    assert sc is not None  # every cell has section points
    cax = fig.add_axes(box(0.25 * width, total - cb_h + 0.05, 0.5 * width, 0.14))
    fig.colorbar(sc, cax=cax, orientation="horizontal", label="|u| (normalised to 1), both panels")
    m = result.modes[k]
    fig.suptitle(
        f"{result.design}: mode {k + 1}, p = {m.pcr_kpa:.3f} kPa, {m.pattern}, n = {m.n}\n"
        f"{result.model}, {result.supports}, {result.dofs} DOFs",
        fontsize=10,
        y=1 - 0.06 / total,
        va="top",
    )
    _atomic(path, lambda p: fig.savefig(p, dpi=150, format="png"))
    plt.close(fig)


def radius(run: ModelRun) -> float:
    """Median radius (mm) of the first cell's wall points."""
    _, _, cx, cy, mask = run.cells[0]
    p = run.points[mask]
    return float(np.median(np.hypot(p[:, 0] - cx, p[:, 1] - cy)))


def convergence_levels(result: FEResult) -> list[tuple[int, float]]:
    """The (DOFs, mode-1 pcr in kPa) pairs of the mesh-convergence study, coarsest first."""
    c = result.convergence
    if c is None:
        return []
    return sorted({(m.dofs, m.pcr_kpa) for m in c.levels})


def observed_rate(levels: Sequence[tuple[int, float]]) -> float | None:
    """Observed convergence order in the mesh size h ~ DOFs^(-1/2) of a shell, from the last three
    levels (Richardson): p = log(|e1| / |e2|) / log(h1 / h2) with e = successive differences,
    for refinements by a non-constant ratio. None with fewer than three levels or a difference of
    zero."""
    if len(levels) < 3:
        return None
    (n0, p0), (n1, p1), (n2, p2) = sorted(levels)[-3:]
    d1, d2 = p1 - p0, p2 - p1
    if d1 * d2 <= 0:  # no change, or an oscillating sequence: no order to observe
        return None
    h0, h1, h2 = (n**-0.5 for n in (n0, n1, n2))
    ratio = d1 / d2

    # d1 / d2 = (h0^p - h1^p) / (h1^p - h2^p); solve for p by bisection (monotone in p > 0)
    def f(p: float) -> float:
        return (h0**p - h1**p) / (h1**p - h2**p) - ratio

    lo, hi = 0.05, 12.0
    if f(lo) * f(hi) > 0:  # the differences do not shrink like any power of h in that range
        return None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if f(lo) * f(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def plot_convergence(
    levels: Sequence[tuple[int, float]], path: Path, title: str, chosen_dofs: int | None = None
) -> float | None:
    """Mode-1 pcr against DOFs for each mesh level (at least two); with three or more levels the
    observed order is fitted and written on the plot; the level with ``chosen_dofs`` (the
    result's own mesh) is labelled as such. Returns that order (None below three)."""
    levels = sorted(levels)
    if len(levels) < 2:
        raise ValueError(f"convergence plot: {len(levels)} mesh levels given, need at least 2")
    dofs = np.array([n for n, _ in levels], dtype=float)
    pcr = np.array([p for _, p in levels])
    rate = observed_rate(levels)
    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=150)
    ax.plot(dofs, pcr, "o-", color="#4c78a8")
    for n, p in zip(dofs, pcr, strict=True):
        label = f"{p:.4f} kPa" + (" (this result)" if n == chosen_dofs else "")
        ax.annotate(label, (n, p), textcoords="offset points", xytext=(0, 9), ha="center", fontsize=8)
    span = pcr.max() - pcr.min() or abs(pcr.max()) * 0.01
    ax.set_ylim(pcr.min() - 0.35 * span, pcr.max() + 0.45 * span)  # room for the point labels
    ax.set_xlim(dofs.min() / 1.35, dofs.max() * 1.35)
    ax.set_xscale("log")
    ax.set_xlabel("degrees of freedom")
    ax.set_ylabel("$p_{cr}$ of mode 1 (kPa)")
    diff = 100 * (pcr[-1] - pcr[-2]) / pcr[-1]  # on refining, relative to the finer (as the JSON)
    if len(levels) < 3:
        note = f"{len(levels)} meshes: last refinement {diff:+.2f} %; an observed rate needs 3 meshes"
    elif rate is None:
        note = f"{len(levels)} meshes: last refinement {diff:+.2f} %; no observed rate (changes not monotone)"
    else:
        note = f"{len(levels)} meshes: last refinement {diff:+.2f} %, observed order {rate:.2f} in h"
    ax.set_title(f"{title}\n{note}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    _atomic(path, lambda p: fig.savefig(p, dpi=150, format="png"))
    plt.close(fig)
    return rate


def write_outputs(result: FEResult, run: ModelRun, out_dir: Path) -> list[Path]:
    """Write ``fe_result.json``, ``fe_modes.vtu``, ``fe_modes.pvd`` with ``fe_modes/mode_NN.vtu``,
    ``fe_mode1.png`` and (if computed) ``fe_convergence.png`` into ``out_dir``; returns the paths
    written."""
    out_dir = Path(out_dir)
    try:
        return _write_all(result, run, out_dir)
    except OSError as exc:
        raise StageError(f"FE outputs: cannot write into {out_dir}: {exc.strerror or exc}") from None


def _write_all(result: FEResult, run: ModelRun, out_dir: Path) -> list[Path]:
    paths = [out_dir / "fe_result.json", out_dir / "fe_modes.vtu", out_dir / "fe_mode1.png"]
    _atomic(paths[0], lambda p: p.write_text(json.dumps(result.as_dict(), indent=2)))
    volume = getattr(run, "to_meshio", None)  # a solid run writes its tetrahedra
    _atomic(paths[1], lambda p: write_vtu(p, volume() if volume else to_meshio(run, result=result)))
    plot_mode(run, result, paths[2])
    if volume is None:  # the shell's surface modes, one per time step
        paths += write_mode_series(run, result, out_dir / "fe_modes.pvd")
    if result.convergence is not None:
        paths.append(out_dir / "fe_convergence.png")
        title = f"{result.design}: mesh convergence"
        plot_convergence(convergence_levels(result), paths[-1], title, chosen_dofs=result.dofs)
    return paths
