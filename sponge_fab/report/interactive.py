"""Interactive 3-D views for the report, drawn by plotly.js inlined in the page (works offline).

Meshes travel as base64 typed arrays (float32 points, uint32 triangles, int16 mode shapes) inside
``<script type="application/json">`` blocks; one small script turns them into plotly ``mesh3d``
traces. Views: the body with a cut-away, the exploded molds labelled, and a :class:`ShapeSet` (FE
mode shapes, or any other family of displacement fields on one mesh, e.g. nonlinear inflation
states) with a selector and a deformation-scale slider.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import trimesh


@dataclass(frozen=True)
class ShapeSet:
    """Displacement fields on one triangle mesh: ``points`` (nv, 3) mm, ``triangles`` (nt, 3);
    ``shapes`` are (label, displacement (nv, 3) with max |u| = 1); ``scale_mm`` is the default
    drawn size of the largest displacement and ``max_scale_mm`` the slider's end."""

    points: np.ndarray
    triangles: np.ndarray
    shapes: tuple[tuple[str, np.ndarray], ...]
    scale_mm: float
    max_scale_mm: float


@dataclass(frozen=True)
class MeshPart:
    """One coloured mesh in a view, optionally labelled at ``anchor`` (mm)."""

    name: str
    mesh: trimesh.Trimesh
    colour: str
    anchor: np.ndarray | None = None
    visible: bool = True


@cache
def plotly_js() -> str:
    """plotly.js (minified), to inline once in the page."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def _b64(a: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _mesh_payload(part: MeshPart) -> dict:
    return {
        "name": part.name,
        "colour": part.colour,
        "visible": part.visible,
        "v": _b64(part.mesh.vertices, "<f4"),
        "f": _b64(part.mesh.faces, "<u4"),
    }


def _block(view_id: str, kind: str, payload: dict, title: str, controls: str = "") -> str:
    data = json.dumps({"kind": kind, "title": title, **payload}, separators=(",", ":"))
    return (
        f"<div class='view3d'><p class='view-title'>{html.escape(title)}</p>"
        f"<div class='view-controls'>{controls}</div>"
        f"<div id='{view_id}' class='sf-view' data-kind='{kind}'></div>"
        f"<script type='application/json' id='{view_id}-data'>{data}</script></div>"
    )


def parts_view(
    view_id: str, title: str, parts: Sequence[MeshPart], toggles: Sequence[tuple[str, Sequence[bool]]] = ()
) -> str:
    """A view of coloured meshes; parts with an ``anchor`` get a 3-D label; ``toggles`` are
    buttons (label, visibility per part)."""
    labels = [
        {"text": p.name, "at": [float(v) for v in p.anchor], "colour": p.colour}
        for p in parts
        if p.anchor is not None
    ]
    payload = {
        "parts": [_mesh_payload(p) for p in parts],
        "labels": labels,
        "toggles": [{"label": t, "visible": list(map(bool, vis))} for t, vis in toggles],
    }
    return _block(view_id, "parts", payload, title)


def shapes_view(view_id: str, title: str, shapes: ShapeSet, what: str = "mode") -> str:
    """A deformed-mesh view with a ``what`` selector and a deformation-scale slider."""
    disp = np.stack([d for _, d in shapes.shapes])
    peak = float(np.abs(disp).max()) or 1.0
    payload = {
        "v": _b64(shapes.points, "<f4"),
        "f": _b64(shapes.triangles, "<u4"),
        # each field quantised to int16 (relative error below 2e-5 of its largest component)
        "u": [_b64(np.round(d / peak * 32767), "<i2") for d in disp],
        "peak": peak,
        "scale": shapes.scale_mm,
    }
    options = "".join(
        f"<option value='{k}'>{html.escape(label)}</option>" for k, (label, _) in enumerate(shapes.shapes)
    )
    step = shapes.max_scale_mm / 100
    controls = (
        f"<label>{html.escape(what)} <select id='{view_id}-select'>{options}</select></label> "
        f"<label>deformation drawn as <input type='range' id='{view_id}-scale' min='0' "
        f"max='{shapes.max_scale_mm:.4g}' step='{step:.4g}' value='{shapes.scale_mm:.4g}'> "
        f"<output id='{view_id}-scale-out'>{shapes.scale_mm:.1f}</output> mm</label>"
    )
    return _block(view_id, "shapes", payload, title, controls)


SCRIPT = r"""
(function () {
  function bytes(b64) {
    const s = atob(b64), out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out.buffer;
  }
  function mesh(v64, f64) {
    const v = new Float32Array(bytes(v64)), f = new Uint32Array(bytes(f64));
    const m = {x: [], y: [], z: [], i: [], j: [], k: []};
    for (let a = 0; a < v.length; a += 3) { m.x.push(v[a]); m.y.push(v[a + 1]); m.z.push(v[a + 2]); }
    for (let a = 0; a < f.length; a += 3) { m.i.push(f[a]); m.j.push(f[a + 1]); m.k.push(f[a + 2]); }
    return m;
  }
  const lighting = {ambient: 0.45, diffuse: 0.7, specular: 0.15, roughness: 0.6, fresnel: 0.1};
  // The eye looks along the array's diagonal, so the y axis does not stand upright beside z and
  // their ticks do not pile onto one line at the left edge; few ticks, small, on every axis.
  const axis = function (t) { return {title: {text: t, font: {size: 12}}, nticks: 5, tickfont: {size: 10}}; };
  const scene = {aspectmode: 'data', xaxis: axis('x (mm)'), yaxis: axis('y (mm)'), zaxis: axis('z (mm)'),
                 camera: {eye: {x: -1.9, y: -2.1, z: 1.35}}};
  const config = {displaylogo: false, responsive: true, scrollZoom: false};
  function layout(d, extra) {
    return Object.assign({margin: {l: 0, r: 0, t: 30, b: 0},
                          scene: Object.assign({}, scene), showlegend: false, uirevision: 'keep'}, extra);
  }
  function parts(el, d) {
    const traces = d.parts.map(function (p) {
      return Object.assign(mesh(p.v, p.f), {type: 'mesh3d', name: p.name, color: p.colour,
        flatshading: false, lighting: lighting, visible: p.visible, hoverinfo: 'name'});
    });
    const annotations = d.labels.map(function (l) {
      return {x: l.at[0], y: l.at[1], z: l.at[2], text: l.text, showarrow: true, arrowhead: 0,
              ax: 40, ay: -30, font: {size: 13, color: l.colour}, bgcolor: 'rgba(255,255,255,0.85)'};
    });
    const menus = d.toggles.length ? [{type: 'buttons', direction: 'right', x: 0, y: 1.0,
      xanchor: 'left', yanchor: 'top', buttons: d.toggles.map(function (t) {
        return {label: t.label, method: 'restyle', args: ['visible', t.visible]};
      })}] : [];
    const lay = layout(d, {updatemenus: menus});
    lay.scene.annotations = annotations;
    return Plotly.newPlot(el, traces, lay, config);
  }
  function shapes(el, d) {
    const base = mesh(d.v, d.f), n = base.x.length;
    const fields = d.u.map(function (b) { return new Int16Array(bytes(b)); });
    const sel = document.getElementById(el.id + '-select');
    const slider = document.getElementById(el.id + '-scale');
    const out = document.getElementById(el.id + '-scale-out');
    function deformed(k, s) {
      const u = fields[k], f = s * d.peak / 32767, x = new Array(n), y = new Array(n), z = new Array(n),
            mag = new Array(n);
      for (let a = 0; a < n; a++) {
        const ux = u[3 * a], uy = u[3 * a + 1], uz = u[3 * a + 2];
        x[a] = base.x[a] + f * ux; y[a] = base.y[a] + f * uy; z[a] = base.z[a] + f * uz;
        mag[a] = Math.sqrt(ux * ux + uy * uy + uz * uz) * d.peak / 32767;
      }
      return {x: x, y: y, z: z, mag: mag};
    }
    const first = deformed(0, d.scale);
    const trace = {type: 'mesh3d', x: first.x, y: first.y, z: first.z, i: base.i, j: base.j, k: base.k,
      intensity: first.mag, colorscale: 'Viridis', cmin: 0, cmax: 1, flatshading: false,
      lighting: lighting, colorbar: {title: {text: '|u|'}, len: 0.6}, hoverinfo: 'skip'};
    function update() {
      const s = parseFloat(slider.value), m = deformed(parseInt(sel.value, 10), s);
      out.textContent = s.toFixed(1);
      return Plotly.restyle(el, {x: [m.x], y: [m.y], z: [m.z], intensity: [m.mag]}, [0]);
    }
    sel.addEventListener('change', update);
    slider.addEventListener('input', update);
    return Plotly.newPlot(el, [trace], layout(d, {}), config);
  }
  const kinds = {parts: parts, shapes: shapes};
  // Each view is drawn when it first comes near the screen, so opening the page stays quick;
  // sfRenderAll() draws every view now (the browser test uses it; print hides the views).
  const pending = new Map();
  function draw(el) {
    if (!pending.has(el)) {
      const d = JSON.parse(document.getElementById(el.id + '-data').textContent);
      pending.set(el, Promise.resolve(kinds[d.kind](el, d)).then(function () {
        el.dataset.ready = '1';
      }, function (err) { console.error('3-D view ' + el.id + ' failed: ' + err); }));
    }
    return pending.get(el);
  }
  const views = Array.from(document.querySelectorAll('.sf-view'));
  window.sfRenderAll = function () { return Promise.all(views.map(draw)); };
  if ('IntersectionObserver' in window) {
    const watch = new IntersectionObserver(function (entries) {
      entries.forEach(function (e) { if (e.isIntersecting) { watch.unobserve(e.target); draw(e.target); } });
    }, {rootMargin: '300px'});
    views.forEach(function (el) { watch.observe(el); });
  } else {
    window.sfRenderAll();
  }
})();
"""


def scripts() -> str:
    """The ``<script>`` elements the views need (plotly.js once, then the view builder)."""
    return f"<script>{plotly_js()}</script>\n<script>{SCRIPT}</script>"
