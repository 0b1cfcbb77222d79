"""The pre-fabrication report: one self-contained HTML file (pictures embedded as base64 PNG).

The report reads only what the earlier stages produced (a :class:`ReportData`); it computes nothing
new, so every number in it is the number in the manifest.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path

from sponge_fab.design import Design

STATUS_COLOURS = {"pass": "#2e7d32", "warn": "#b26a00", "fail": "#c62828", "skip": "#666666"}


@dataclass(frozen=True)
class Check:
    """One pre-fabrication check: name, status (pass | warn | fail | skip) and a detail line."""

    name: str
    status: str
    detail: str = ""


@dataclass
class ReportData:
    """Everything the report shows. Pressures in kPa, volumes in mL, masses in g."""

    design: Design
    design_sha256: str
    cells: list[dict]  # row, col, h_mm, analytical {pcr_kpa, n}, fe {mode, pcr_kpa, n, share} | None
    windows: list[dict] = field(default_factory=list)  # label, lo_kpa, hi_kpa, note, ok
    fe: dict | None = None  # pattern, modes [{pcr_kpa, pattern}], dofs, convergence, note
    casting: dict | None = None  # profile, parts [{name, pour, bed_ok}], pours, steps
    checks: list[Check] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    images: dict[str, Path] = field(default_factory=dict)  # key -> PNG
    versions: dict[str, str] = field(default_factory=dict)
    fe_skipped_reason: str | None = None


def _img(path: Path | None, alt: str) -> str:
    if path is None or not Path(path).is_file():
        return f"<p class='muted'>({html.escape(alt)}: not available)</p>"
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"<img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'>"


def _e(x: object) -> str:
    return html.escape(str(x))


def _cell_table(cells: list[dict]) -> str:
    head = ("<tr><th>row</th><th>col</th><th>h (mm)</th><th>analytical p<sub>cr</sub> (kPa)</th>"
            "<th>n</th><th>FE mode</th><th>FE p<sub>cr</sub> (kPa)</th><th>FE n</th><th>FE share</th>"
            "<th>FE / analytical</th></tr>")
    rows = []
    for c in cells:
        a, fe = c["analytical"], c.get("fe")
        if fe:
            ratio = fe["pcr_kpa"] / a["pcr_kpa"]
            agree = "agree" if c.get("agree", True) else "disagree"
            fe_cols = (f"<td>{fe['mode']}</td><td>{fe['pcr_kpa']:.3f}</td><td>{fe['n']}</td>"
                       f"<td>{fe.get('share', float('nan')):.2f}</td>"
                       f"<td class='{agree}'>{ratio:.2f}</td>")
        elif c.get("fe_reached") is False:
            fe_cols = (f"<td colspan='5' class='disagree'>FE found no buckling pressure: "
                       f"{_e(c.get('fe_reason', ''))}</td>")
        else:
            fe_cols = "<td colspan='5' class='muted'>FE not run</td>"
        rows.append(f"<tr><td>{c['row']}</td><td>{c['col']}</td><td>{c['h_mm']:g}</td>"
                    f"<td>{a['pcr_kpa']:.3f}</td><td>{a['n']}</td>{fe_cols}</tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def _windows(windows: list[dict]) -> str:
    if not windows:
        return "<p>All cells buckle together: one group, no selective actuation windows.</p>"
    items = []
    for w in windows:
        cls = "pass" if w.get("ok", True) else "fail"
        items.append(f"<li class='{cls}'><b>{_e(w['label'])}</b>: {w['lo_kpa']:.2f} – "
                     f"{w['hi_kpa']:.2f} kPa. {_e(w.get('note', ''))}</li>")
    return f"<ol>{''.join(items)}</ol>"


def _fe(data: ReportData) -> str:
    if data.fe is None:
        reason = data.fe_skipped_reason or "not run"
        return f"<p class='muted'>FE stage skipped: {_e(reason)}.</p>"
    fe = data.fe
    modes = "".join(
        f"<tr><td>{k + 1}</td><td>{m['pcr_kpa']:.3f}</td><td>{_e(m.get('pattern', ''))}</td></tr>"
        for k, m in enumerate(fe.get("modes", []))
    )
    conv = fe.get("convergence") or {}
    conv_txt = ""
    if conv:
        conv_txt = (f"<p>Mesh convergence: p<sub>cr</sub> = {conv['pcr_kpa']:.4f} kPa at the chosen "
                    f"mesh, {conv['pcr_refined_kpa']:.4f} kPa at one refinement "
                    f"({100 * conv['rel_diff']:+.2f} %).</p>")
    return (
        f"<p>Model: {_e(fe.get('model', ''))}, {fe.get('dofs', '?')} DOFs. Mode 1 pattern: "
        f"<b>{_e(fe.get('pattern', ''))}</b>. {_e(fe.get('note', ''))}</p>"
        f"<div class='row'>{_img(data.images.get('fe_mode'), 'FE mode 1')}"
        f"{_img(data.images.get('fe_convergence'), 'mesh convergence')}</div>"
        f"<table><tr><th>mode</th><th>p<sub>cr</sub> (kPa)</th><th>pattern</th></tr>{modes}</table>"
        f"{conv_txt}"
    )


def _casting(data: ReportData) -> str:
    c = data.casting
    if c is None:
        return "<p class='muted'>No mold parts were generated.</p>"
    parts = "".join(f"<li>{_e(p['name'])} (pour: {_e(p.get('pour', ''))})</li>" for p in c["parts"])
    pours = "".join(
        f"<tr><td>{_e(p['pour'])}</td><td>{_e(p.get('region', ''))}</td><td>{p['volume_ml']:.1f}</td>"
        f"<td>{p['mix_ml']:.1f}</td><td>{p['mix_g']:.1f}</td></tr>" for p in c["pours"]
    )
    steps = "".join(f"<li>{_e(s)}</li>" for s in c["steps"])
    return (
        f"<p>Process profile: <b>{_e(c['profile'])}</b>. Strategy: {_e(c.get('strategy', ''))}. "
        f"Waste margin: {100 * c.get('waste_margin', 0):.0f} %.</p>"
        f"{_img(data.images.get('molds'), 'mold parts, exploded')}"
        f"<h3>Parts to print</h3><ul>{parts}</ul>"
        "<h3>Elastomer to mix</h3><table><tr><th>pour</th><th>forms</th><th>part volume (mL)</th>"
        f"<th>mix (mL)</th><th>mix (g)</th></tr>{pours}</table>"
        f"<h3>Casting steps</h3><ol>{steps}</ol>"
    )


def _checks(checks: list[Check]) -> str:
    rows = "".join(
        f"<tr><td>{_e(c.name)}</td><td style='color:{STATUS_COLOURS.get(c.status, '#000')}'>"
        f"<b>{_e(c.status)}</b></td><td>{_e(c.detail)}</td></tr>" for c in checks
    )
    return f"<table><tr><th>check</th><th>result</th><th>detail</th></tr>{rows}</table>"


CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{margin-bottom:0}.muted{color:#777}table{border-collapse:collapse;margin:.6em 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f0f0f0}
img{max-width:100%;height:auto;border:1px solid #eee}.row{display:flex;gap:1em;flex-wrap:wrap}
.row img{max-width:48%}.warn{background:#fff4e0;border-left:4px solid #b26a00;padding:.5em 1em}
li.fail{color:#c62828}td.disagree{background:#ffe0e0}td.agree{background:#e6f4e6}
"""


def render_report(data: ReportData) -> str:
    """The report as one HTML string that opens offline in any browser."""
    d = data.design
    warn = "".join(f"<li>{_e(w)}</li>" for w in data.warnings)
    warn_block = (f"<div class='warn'><b>Before you print</b><ul>{warn}</ul></div>" if warn
                  else "<p>No warnings.</p>")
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
<div class="row">{_img(data.images.get('body'), 'body cut-away')}
{_img(data.images.get('lattice'), 'cell map')}</div>
<h2>Cells</h2>{_cell_table(data.cells)}
<h2>Actuation sequence</h2>{_windows(data.windows)}
<h2>Finite-element check</h2>{_fe(data)}
<h2>Design space</h2>{_img(data.images.get('map'), 'design-space map')}
<h2>Casting plan</h2>{_casting(data)}
<h2>Checks</h2>{_checks(data.checks)}
<p class="muted">Versions: {versions}</p>
</body></html>
"""
