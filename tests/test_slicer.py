"""The printed files as a slicer reads them: PrusaSlicer (Debian's ``prusa-slicer``) loads every
part's STL and 3MF as one manifold object of the right volume, shows each 3MF object under its
part's name (also after re-exporting), and slices a mold with the print settings its 3MF carries.

Without ``prusa-slicer`` on PATH these tests skip, except in CI (``CI=true``; ``.ci/run`` installs
it), where a missing slicer is a failure.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from sponge_fab.casting.export import export_molds
from sponge_fab.design import load_design
from sponge_fab.export import read_manifest
from sponge_fab.profiles import load_profile


def _slicer() -> str:
    exe = shutil.which("prusa-slicer")
    if exe is None:
        if os.environ.get("CI") == "true":
            pytest.fail("prusa-slicer is not installed; .ci/run installs it with apt-get")
        pytest.skip("prusa-slicer is not installed (apt-get install prusa-slicer)")
    return exe


def _run(*args: str | Path, cwd: Path) -> str:
    res = subprocess.run([_slicer(), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return res.stdout


@pytest.fixture(scope="module")
def molds_out(templates, tmp_path_factory):
    out = tmp_path_factory.mktemp("slicer") / "gripper"
    export_molds(load_design(templates / "gripper4x2.yaml"), out)
    return out


def test_every_part_file_is_one_manifold_object_of_its_volume(molds_out):
    _slicer()
    man = read_manifest(molds_out)
    for part in man["parts"]:
        for fmt in ("stl", "3mf"):
            text = _run("--info", part["files"][fmt], cwd=molds_out)
            info = dict(re.findall(r"^(\w+) = +(.+)$", text, flags=re.M))
            assert info["manifold"] == "yes", (part["name"], fmt, text)
            assert int(info["number_of_parts"]) == 1
            assert float(info["volume"]) == pytest.approx(part["volume_mm3"][fmt], rel=1e-4)
            assert float(info["min_z"]) == pytest.approx(0.0, abs=1e-6) or part["role"] == "body"


def test_3mf_objects_carry_their_part_names_through_a_reexport(molds_out, tmp_path):
    man = read_manifest(molds_out)
    for part in man["parts"]:
        label = part["name"].removeprefix(man["design"]["name"] + "_")
        again = tmp_path / f"{label}.3mf"
        _run("--export-3mf", "-o", again, part["files"]["3mf"], cwd=molds_out)
        config = zipfile.ZipFile(again).read("Metadata/Slic3r_PE_model.config").decode()
        assert f'key="name" value="{label}"' in config, (label, config[:500])


def test_a_mold_slices_with_the_print_settings_of_its_3mf(molds_out, tmp_path):
    """PrusaSlicer's own default layer height is 0.3 mm: the G-code's 0.2 mm comes from the file."""
    prof = load_profile("fdm-0.4")
    gcode = tmp_path / "inlet_pin.gcode"
    _run("--export-gcode", "-o", gcode, "gripper4x2_inlet_pin.3mf", cwd=molds_out)
    text = gcode.read_text()
    settings = dict(re.findall(r"^; (\w+) = (.*)$", text, flags=re.M))
    assert float(settings["layer_height"]) == prof.layer_height_mm
    assert int(settings["perimeters"]) == prof.perimeters
    assert settings["fill_density"] == f"{prof.infill_percent}%"
    assert settings["support_material"] == "0" and settings["support_material_auto"] == "0"
