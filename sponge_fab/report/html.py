"""The pre-fabrication report: one self-contained HTML file (pictures embedded as base64 PNG,
plotly.js inlined for the interactive 3-D views, so it opens offline).

The report reads only what the earlier stages produced (a :class:`ReportData` built from their
typed results); it computes nothing new, so every number in it is the number in the manifest.
Every picture is shown at its own aspect ratio and at most at the size it was drawn for; the
interactive views are left out of the printed page, where the static pictures stand in for them.
"""

from __future__ import annotations

import base64
import html
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sponge_fab.design import Design
from sponge_fab.report.advice import Advice, advise
from sponge_fab.report.interactive import scripts
from sponge_fab.solve.result import FEResult

STATUS_COLOURS = {"pass": "#2e7d32", "warn": "#b26a00", "fail": "#c62828", "skip": "#666666"}


@dataclass(frozen=True)
class Check:
    """One pre-fabrication check: name, status (pass | warn | fail | skip) and a detail line."""

    name: str
    status: str
    detail: str = ""


@dataclass
class ReportData:
    """Everything the report shows. Pressures in kPa, volumes in mL, masses in g.

    ``fe`` is the FE stage's own :class:`FEResult` (with its mesh check); ``views`` maps a place
    in the report (``body``, ``molds``, ``fe_modes``, ``inflation``) to the HTML of an
    interactive view.
    """

    design: Design
    design_sha256: str
    cells: list[dict]  # row, col, h_mm, analytical {pcr_kpa, n}, fe {mode, pcr_kpa, n, share} | None
    windows: list[dict] = field(default_factory=list)  # label, lo_kpa, hi_kpa, note, ok
    fe: FEResult | None = None
    casting: dict | None = None  # profile, strategy, parts [{name, pour}], pours, steps, waste_margin
    checks: list[Check] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    images: dict[str, Path] = field(default_factory=dict)  # key -> PNG
    views: dict[str, str] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    fe_skipped_reason: str | None = None
    tolerance_html: str = ""  # the fabrication-tolerance section (sweep.tolerance), its own <h2>
    model_uncertainty: str = ""  # shell vs solid pcr (solve.uncertainty.model_uncertainty)
    nonlinear: Any = None  # solve.inflate.InflationResult of build --nonlinear (None without it)


def png_size(data: bytes) -> tuple[int, int, float]:
    """Width and height (pixels) of a PNG and its resolution in dots per inch (96 if unstated)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    width, height = struct.unpack(">II", data[16:24])
    dpi = 96.0
    pos = 8
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        if kind == b"pHYs":
            ppx, _, unit = struct.unpack(">IIB", data[pos + 8 : pos + 17])
            if unit == 1:
                dpi = ppx * 0.0254
            break
        if kind == b"IDAT":
            break
        pos += 12 + length
    return width, height, dpi


def _img(path: Path | None, alt: str, caption: str = "") -> str:
    """A figure showing the PNG at its natural aspect ratio, never wider than it was drawn for
    (its width in inches at 96 CSS px per inch), so its text reads at its set point size."""
    if path is None or not Path(path).is_file():
        return f"<p class='muted'>({html.escape(alt)}: not available)</p>"
    raw = Path(path).read_bytes()
    w, h, dpi = png_size(raw)
    css_w = round(w * 96 / dpi)
    data = base64.b64encode(raw).decode("ascii")
    cap = f"<figcaption>{caption}</figcaption>" if caption else ""
    return (
        f"<figure class='pic' style='max-width:{css_w}px'><img alt='{html.escape(alt)}' "
        f"width='{w}' height='{h}' src='data:image/png;base64,{data}'>{cap}</figure>"
    )


def _e(x: object) -> str:
    return html.escape(str(x))


def _cell_table(cells: list[dict]) -> str:
    head = (
        "<tr><th>row</th><th>col</th><th>h (mm)</th><th>analytical p<sub>cr</sub> (kPa)</th>"
        "<th>n</th><th>FE mode</th><th>FE p<sub>cr</sub> (kPa)</th><th>FE n</th><th>FE share</th>"
        "<th>FE / analytical</th></tr>"
    )
    rows = []
    for c in cells:
        a, fe = c["analytical"], c.get("fe")
        if fe:
            ratio = fe["pcr_kpa"] / a["pcr_kpa"]
            agree = "agree" if c.get("agree", True) else "disagree"
            fe_cols = (
                f"<td>{fe['mode']}</td><td>{fe['pcr_kpa']:.3f}</td><td>{fe['n']}</td>"
                f"<td>{fe.get('share', float('nan')):.2f}</td>"
                f"<td class='{agree}'>{ratio:.2f}</td>"
            )
        elif c.get("fe_reached") is False:
            fe_cols = (
                f"<td colspan='5' class='disagree'>FE found no buckling pressure: "
                f"{_e(c.get('fe_reason', ''))}</td>"
            )
        else:
            fe_cols = "<td colspan='5' class='muted'>FE not run</td>"
        rows.append(
            f"<tr><td>{c['row']}</td><td>{c['col']}</td><td>{c['h_mm']:g}</td>"
            f"<td>{a['pcr_kpa']:.3f}</td><td>{a['n']}</td>{fe_cols}</tr>"
        )
    return f"<table>{head}{''.join(rows)}</table>"


def _windows(windows: list[dict]) -> str:
    if not windows:
        return "<p>All cells buckle together: one group, no selective actuation windows.</p>"
    items = []
    for w in windows:
        cls = "pass" if w.get("ok", True) else "fail"
        items.append(
            f"<li class='{cls}'><b>{_e(w['label'])}</b>: {w['lo_kpa']:.2f} – "
            f"{w['hi_kpa']:.2f} kPa. {_e(w.get('note', ''))}</li>"
        )
    return f"<ol>{''.join(items)}</ol>"


def _fe(data: ReportData) -> str:
    r = data.fe
    if r is None:
        reason = data.fe_skipped_reason or "not run"
        return f"<p class='muted'>FE stage skipped: {_e(reason)}.</p>"
    m1 = r.modes[0]
    modes = "".join(
        f"<tr><td>{k + 1}</td><td>{m.pcr_kpa:.3f}</td><td>{_e(m.pattern)}</td><td>{m.n}</td>"
        f"<td>{len(m.cells)}</td></tr>"
        for k, m in enumerate(r.modes[:6])
    )
    conv = r.convergence
    if conv is not None:
        lo, hi = conv.pair
        conv_txt = (
            f"<p>Mesh convergence (mode 1): {lo.pcr_kpa:.4f} kPa on the {_e(lo.fidelity)} mesh "
            f"({lo.dofs} DOFs), {hi.pcr_kpa:.4f} kPa on the {_e(hi.fidelity)} mesh ({hi.dofs} DOFs): "
            f"{100 * conv.change:+.2f} %. "
        )
        conv_txt += (
            "This result is the finer of the two. Each mesh level at least halves the error of "
            "these models (measured on every template), so the change bounds this result's error. "
            if conv.evidence == "coarser"
            else "This result is the coarser of the two; the finer mesh's own error comes on top. "
        )
        conv_txt += _e(conv.rule)
        conv_txt += (
            " Two meshes show the size of the last change but not an observed rate of "
            "convergence; that needs three.</p>"
            if len(conv.levels) < 3
            else "</p>"
        )
    else:
        conv_txt = "<p class='muted'>No mesh-convergence study in this build (--mesh-check off).</p>"
    if data.model_uncertainty:
        conv_txt += (
            f"<p>{_e(data.model_uncertainty[0].upper() + data.model_uncertainty[1:])}. The shell is a "
            "mid-surface model of walls that are thick for a shell; this is how far it may sit from a "
            "3-D solid model of the same body (<code>validate --model solid</code> measures it on "
            "this design).</p>"
        )
    inflation = data.views.get("inflation") or (
        "<p class='muted'>Nonlinear inflation: not run in this build (<code>sponge-fab build "
        "--nonlinear</code> adds it; <code>sponge-fab inflate</code> runs it alone).</p>"
        if data.nonlinear is None
        else ""
    )
    return (
        f"<p>Model: {_e(r.model)} ({_e(r.supports)}), {_e(r.fidelity)} mesh, {r.dofs} degrees of "
        f"freedom.</p><p>Mode 1 buckles at <b>{m1.pcr_kpa:.3f} kPa</b>: pattern <b>{_e(m1.pattern)}"
        f"</b>, n = {m1.n} lobes, {len(m1.cells)} of {len(r.cells)} cells taking part.</p>"
        f"<div class='figrow'>{_img(data.images.get('fe_mode'), 'FE mode 1')}"
        f"{_img(data.images.get('fe_convergence'), 'mesh convergence')}</div>{conv_txt}"
        f"{data.views.get('fe_modes', '')}"
        "<table><tr><th>mode</th><th>p<sub>cr</sub> (kPa)</th><th>pattern</th><th>n</th>"
        f"<th>cells taking part</th></tr>{modes}</table>{inflation}"
    )


def _casting(data: ReportData) -> str:
    c = data.casting
    if c is None:
        return "<h2>Casting plan</h2><p class='muted'>No mold parts were generated.</p>"
    parts = "".join(f"<li>{_e(p['name'])} (pour: {_e(p.get('pour', ''))})</li>" for p in c["parts"])
    pours = "".join(
        f"<tr><td>{_e(p['pour'])}</td><td>{_e(p.get('region', ''))}</td><td>{p['volume_ml']:.1f}</td>"
        f"<td>{p['mix_ml']:.1f}</td><td>{p['mix_g']:.1f}</td></tr>"
        for p in c["pours"]
    )
    steps = "".join(f"<li>{_e(s)}</li>" for s in c["steps"])
    return (
        # the heading, the line under it and the picture go onto one printed page together
        "<div class='keep'><h2>Casting plan</h2>"
        f"<p>Process profile: <b>{_e(c['profile'])}</b>. Strategy: {_e(c.get('strategy', ''))}. "
        f"Waste margin: {100 * c.get('waste_margin', 0):.0f} %.</p>"
        f"{_img(data.images.get('molds'), 'mold parts, exploded')}</div>{data.views.get('molds', '')}"
        f"<h3>Parts to print</h3><ul>{parts}</ul>"
        "<h3>Elastomer to mix</h3><table><tr><th>pour</th><th>forms</th><th>part volume (mL)</th>"
        f"<th>mix (mL)</th><th>mix (g)</th></tr>{pours}</table>"
        f"<h3>Casting steps</h3><ol>{steps}</ol>"
    )


def _checks(checks: list[Check]) -> str:
    rows = "".join(
        f"<tr><td>{_e(c.name)}</td><td class='status' style='color:{STATUS_COLOURS.get(c.status, '#000')}'>"
        f"<b>{_e(c.status)}</b></td><td class='text'>{_e(c.detail)}</td></tr>"
        for c in checks
    )
    return f"<table><tr><th>check</th><th>result</th><th>detail</th></tr>{rows}</table>"


def _advice(items: list[Advice]) -> str:
    if not items:
        return "<p>No warnings.</p>"
    out = []
    for a in sorted(items, key=lambda a: a.level != "warning"):
        out.append(
            f"<div class='advice {a.level}'><p class='advice-title'><b>{_e(a.title)}</b></p>"
            f"<p><i>Why it matters:</i> {_e(a.why)}</p><p><i>What to do:</i> {_e(a.todo)}</p>"
            f"<details><summary>technical detail</summary><p>{_e(a.detail)}</p></details></div>"
        )
    n_warn = sum(a.level == "warning" for a in items)
    head = (
        f"<p><b>Before you print:</b> {n_warn} warning{'s' if n_warn != 1 else ''}, "
        f"{len(items) - n_warn} note{'s' if len(items) - n_warn != 1 else ''}.</p>"
    )
    return head + "".join(out)


CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;
line-height:1.4}
h1{margin-bottom:0}.muted{color:#666}
table{border-collapse:collapse;margin:.6em 0;max-width:100%}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}td{overflow-wrap:anywhere}
th{background:#f0f0f0}td.text{text-align:left}td.status{white-space:nowrap}code{overflow-wrap:anywhere}
figure.pic{margin:.8em 0;width:100%}figure.pic img{display:block;box-sizing:border-box;width:100%;height:auto;
border:1px solid #eee}figcaption{font-size:.9em;color:#555}
.figrow{display:flex;flex-wrap:wrap;gap:0 1.5em;align-items:flex-start}
.advice{border-left:4px solid #b26a00;background:#fff7e8;padding:.3em 1em;margin:.6em 0}
.advice.note{border-left-color:#4c78a8;background:#eef4fb}.advice p{margin:.3em 0}
details summary{cursor:pointer;color:#555}
li.fail{color:#c62828}td.disagree{background:#ffe0e0}td.agree{background:#e6f4e6}
.view3d{margin:1em 0;border:1px solid #ddd;padding:.4em}.sf-view{width:100%;height:520px}
.view-title{margin:.2em 0 .4em;font-weight:600}.view-controls label{margin-right:1.5em}
.view-controls input[type=range]{vertical-align:middle}
@media print{
 body{max-width:none;margin:0;padding:0;font-size:10pt}.view3d{display:none}
 h2{break-after:avoid}h3{break-after:avoid}figure.pic,.advice,tr,.figrow{break-inside:avoid}
 h2,h3,.keep{break-inside:avoid}h2::after,h3::after{content:"";display:block;height:8em;margin-bottom:-8em}
 table{break-inside:avoid}thead{display:table-header-group}
 .figrow{display:block}figure.pic{max-height:none}
}
"""


def _nonlinear(data: ReportData) -> str:
    """The nonlinear inflation section (build --nonlinear): the path's pcr, the pictures, and each
    cell's contact onset where the design gives an object."""
    r = data.nonlinear
    if r is None:
        return ""
    imp = r.imperfection
    if r.pcr_kpa is not None and r.pcr is not None:
        pcr = f"The path buckles at p<sub>cr</sub> = <b>{r.pcr_kpa:.3f} kPa</b> ({_e(r.pcr.rule)} rule)"
    else:
        why = (r.pcr.why if r.pcr else "no path").replace(" (raise --to-volume)", "")
        pcr = (
            f"<b>No pcr on the path</b>: {_e(why)}; <code>sponge-fab inflate --to-volume ML</code> "
            "runs a longer one"
        )
    pattern = f", pattern past it: <b>{_e(r.pattern)}</b>" if r.pattern else ""
    # the seed's own lobes: where they differ from the buckle's, the path had to switch
    seed = f", whose own pattern is {_e(imp['pattern'])}" if imp.get("pattern") else ""
    stopped = f"<p><b>The path stopped early:</b> {_e(r.stopped)}.</p>" if r.stopped else ""
    jumps = "; ".join(
        f"at {sn.dv_mm3 / 1000:.3f} ml from {1000 * sn.p_from_mpa:.3f} to {1000 * sn.p_to_mpa:.3f} kPa"
        + (", computed at fixed volume" if sn.computed else ", read where the path returns")
        for sn in r.snaps
    )
    snapped = (
        f"<p>Snap-back{'s' if len(r.snaps) > 1 else ''}: the volume turns back after the pressure "
        f"maximum, and under volume control the body jumps at fixed volume ({_e(jumps)}); the "
        "states between lie on unstable branches (grey in the curve).</p>"
        if jumps
        else ""
    )
    rows = "".join(
        f"<tr><td>({i}, {j})</td><td>{size:g}</td><td>"
        + (f"{onset:.3f}" if onset is not None else "not reached on the path")
        + "</td></tr>"
        for (i, j), (size, onset) in sorted(r.objects.items())
    )
    onsets = (
        "<table><tr><th>cell</th><th>object diameter (mm)</th><th>contact onset (kPa)</th></tr>"
        f"{rows}</table><p class='muted'>An onset is the pressure at which the pore's inscribed "
        "width at mid-height reaches the object: no contact, friction or force is modelled. Where "
        "the design gives no measured grasp, the grasp windows above use it, widened by the "
        "nonlinear model's margin.</p>"
        if rows
        else "<p class='muted'>No <code>actuation.object_diameter</code> in the design: no contact "
        "onsets.</p>"
    )
    return (
        "<h2>Nonlinear inflation</h2>"
        f"<p>Model: neo-Hookean solid, {_e(r.supports)}, {_e(r.fidelity)} mesh, {r.dofs} degrees of "
        f"freedom; the cavity volume prescribed step by step ({len(r.points) - 1} steps), the "
        f"pressure its Lagrange multiplier; imperfection {imp.get('amplitude_h', 0):g} h of "
        f"{_e(imp.get('shape', 'none'))}{seed}.</p>"
        f"<p>{pcr}{pattern}.</p>{stopped}{snapped}"
        f"<div class='figrow'>{_img(data.images.get('pv'), 'pressure against volume')}"
        f"{_img(data.images.get('pores'), 'pore widths against pressure')}</div>{onsets}"
    )


def render_report(data: ReportData) -> str:
    """The report as one HTML string that opens offline in any browser."""
    d = data.design
    warn_block = _advice([advise(w) for w in data.warnings])
    versions = ", ".join(f"{_e(k)} {_e(v)}" for k, v in sorted(data.versions.items()))
    summary = (
        f"<table><tr><th>lattice</th><td>{d.rows} rows × {d.cols} cols, pitch d = {d.d:g} mm</td></tr>"
        f"<tr><th>cylinders</th><td>R = {d.R:g} mm, L = {d.L:g} mm, h = "
        f"{min(min(r) for r in d.h):g}–{max(max(r) for r in d.h):g} mm</td></tr>"
        f"<tr><th>plates / walls</th><td>t = {d.t:g} mm, a = {d.a:g} mm</td></tr>"
        f"<tr><th>material</th><td>{_e(d.material.name)}: E = {1000 * d.material.E_mpa:.0f} kPa, "
        f"ν = {d.material.nu:.4f}</td></tr>"
        f"<tr><th>inlet</th><td>{_e(d.inlet.side)} wall, tube OD {d.inlet.tube_od:g} mm "
        f"({_e(d.inlet.fitting)})</td></tr>"
        f"<tr><th>design file SHA-256</th><td><code>{_e(data.design_sha256)}</code></td></tr></table>"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>sponge-fab report: {_e(d.name)}</title>
<style>{CSS}</style></head><body>
<h1>{_e(d.name)}</h1><p class="muted">{_e(d.description)} — sponge-fab pre-fabrication report</p>
<h2>Warnings</h2>{warn_block}
<h2>Design</h2>{summary}
<div class="figrow">{_img(data.images.get("body"), "body cut-away")}
{_img(data.images.get("lattice"), "cell map")}</div>{data.views.get("body", "")}
<h2>Cells</h2>{_cell_table(data.cells)}
<h2>Actuation sequence</h2>{_windows(data.windows)}
{data.tolerance_html}
<h2>Finite-element check</h2>{_fe(data)}
{_nonlinear(data)}
<h2>Design space</h2>{_img(data.images.get("map"), "design-space map")}
{_casting(data)}
<h2>Checks</h2>{_checks(data.checks)}
<p class="muted">Versions: {versions}</p>
{scripts() if data.views else ""}
</body></html>
"""
