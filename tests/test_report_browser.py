"""The gripper report opened offline in headless Chromium (Debian's package, driven over the
DevTools protocol): no console errors, pictures at their natural aspect ratio, 3-D views that
draw and react to the mode selector, no text overflowing its box at 800 and 1400 px, and a clean
print to PDF. Screenshots and the PDF are kept in $SPONGE_ARTIFACTS (default tests/artifacts/).

Without Chromium the test is skipped on a workstation; in CI (CI=true) it fails instead.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.chromium import Browser, artifacts_dir, chromium_binary

WIDTHS = (800, 1400)


@pytest.fixture(scope="module")
def browser():
    if chromium_binary() is None:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail("chromium is not installed; CI must install Debian's chromium package")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    with Browser() as b:
        yield b


@pytest.fixture(scope="module")
def gripper_report(tmp_path_factory, templates):
    """The gripper's report with the FE stage at coarse fidelity (mode shapes for the viewer);
    $SPONGE_REPORT names an already built report.html to check instead."""
    if os.environ.get("SPONGE_REPORT"):
        return Path(os.environ["SPONGE_REPORT"])
    out = tmp_path_factory.mktemp("browser") / "gripper4x2"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "sponge_fab",
            "build",
            templates / "gripper4x2.yaml",
            "-o",
            out,
            "--fidelity",
            "coarse",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    return out / "report.html"


IMAGE_RATIOS = """Array.from(document.images).map(function (im) {
  const r = im.getBoundingClientRect();
  return {alt: im.alt, natural: im.naturalWidth / im.naturalHeight, shown: r.width / r.height,
          width: r.width, natural_width: im.naturalWidth};
})"""

# Elements whose content is wider than their box (text cut or spilling over), ignoring the 3-D
# views (plotly sizes its own canvases) and elements that are not shown.
OVERFLOWS = """(function () {
  const bad = [];
  document.querySelectorAll('body *').forEach(function (el) {
    if (el.closest('.sf-view') || el.closest('script') || el.offsetParent === null) return;
    const style = getComputedStyle(el);
    if (style.overflowX === 'visible' && el.scrollWidth > el.clientWidth + 1 && el.clientWidth > 0
        && !['TABLE', 'TBODY', 'TR', 'SVG', 'svg', 'IMG'].includes(el.tagName)) {
      bad.push(el.tagName + '.' + el.className + ': ' + el.scrollWidth + ' > ' + el.clientWidth
               + ' "' + (el.textContent || '').slice(0, 40) + '"');
    }
  });
  const page = document.documentElement;
  if (page.scrollWidth > page.clientWidth + 1) {
    bad.push('page: ' + page.scrollWidth + ' > ' + page.clientWidth);
  }
  return bad;
})()"""


def _clip(b: Browser, selector: str) -> dict:
    b.eval(f"document.querySelector('{selector}').scrollIntoView({{block: 'center'}})")
    r = b.eval(
        f"(function () {{ const r = document.querySelector('{selector}').getBoundingClientRect();"
        " return {x: r.x + window.scrollX, y: r.y + window.scrollY, width: r.width, height: r.height}; })()"
    )
    return r


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


@pytest.mark.slow
def test_gripper_report_in_chromium(browser, gripper_report, report):
    out = artifacts_dir()
    b = browser
    for width in WIDTHS:
        b.set_width(width)
        load_s = b.open(gripper_report)
        b.eval("window.sfRenderAll()")  # the views draw lazily; draw them all now
        b.wait("Array.from(document.querySelectorAll('.sf-view')).every(e => e.dataset.ready === '1')")
        report(f"gripper4x2 report at {width} px: page loaded in {load_s:.2f} s (shared machine)")

        for im in b.eval(IMAGE_RATIOS):
            assert im["shown"] == pytest.approx(im["natural"], rel=0.02), im
            assert im["width"] <= im["natural_width"] + 1, im  # never blown up past its pixels
        assert b.eval(OVERFLOWS) == [], f"text overflows at {width} px"
        b.screenshot(out / f"report_{width}px.png")

        # the mode-shape view draws something and changes when another mode is chosen
        clip = _clip(b, "#view-modes")
        before = _pixels(b.screenshot(clip=clip))
        assert before.std() > 5, "the FE mode view is blank"
        b.eval(
            "(function () { const s = document.getElementById('view-modes-select');"
            " s.value = '1'; s.dispatchEvent(new Event('change')); })()"
        )
        b.eval("new Promise(r => setTimeout(r, 1500))")
        after = _pixels(b.screenshot(clip=clip))
        changed = np.mean(np.any(np.abs(after - before) > 30, axis=2))
        assert changed > 0.002, f"mode selector changed only {changed:.4%} of the view's pixels"
        for view in ("#view-body", "#view-molds"):
            assert _pixels(b.screenshot(clip=_clip(b, view))).std() > 5, f"{view} is blank"
        if width == 1400:
            (out / "view_modes_mode1.png").write_bytes(b.screenshot(clip=clip))

    assert b.console == [], b.console
    pdf = b.pdf(out / "report.pdf")
    assert pdf.startswith(b"%PDF") and len(pdf) > 50_000
    pages = pdf.count(b"/Type /Page") - pdf.count(b"/Type /Pages")
    report(
        f"gripper4x2 report printed to PDF: {pages} pages, {len(pdf) / 1e6:.2f} MB; "
        f"HTML {gripper_report.stat().st_size / 1e6:.2f} MB"
    )
