"""The package as users meet it: data inside the package, declared dependencies, one version, the
command line's help, start-up imports, templates, file modes, and the process profile model.
(The wheel itself is built, installed into a fresh venv and run from an empty folder by
``.ci/wheel_test.sh`` in CI.)"""

from __future__ import annotations

import ast
import json
import os
import re
import stat
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import pytest
from typer.testing import CliRunner

import sponge_fab
from sponge_fab.cli import app
from sponge_fab.errors import DesignError
from sponge_fab.profiles import PROFILE_DIR_ENV, ProcessProfile, load_profile, profile_names

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
COMMANDS = ["predict", "map", "body", "build", "molds", "design", "schedule", "validate", "templates", "new"]
COMMANDS.append("inflate")  # issue 11
# import name -> distribution that provides it
PROVIDERS = {
    "cvxopt": "cvxopt",
    "numpy": "numpy",
    "scipy": "scipy",
    "pydantic": "pydantic",
    "yaml": "pyyaml",
    "typer": "typer",
    "rich": "rich",
    "matplotlib": "matplotlib",
    "mpl_toolkits": "matplotlib",
    "cadquery": "cadquery",
    "OCP": "cadquery-ocp",  # imported directly (STEP headers), so declared with its own range
    "manifold3d": "manifold3d",
    "trimesh": "trimesh",
    "ngsolve": "ngsolve",
    "netgen": "ngsolve",
    "meshio": "meshio",
    "gmsh": "gmsh",
    "vtk": "vtk",
    "vtkmodules": "vtk",
    "plotly": "plotly",
    "threadpoolctl": "threadpoolctl",
}


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "sponge_fab", *args], cwd=cwd, env=env, capture_output=True, text=True
    )


# -- data inside the package ----------------------------------------------------------------------


def test_top_level_data_folders_are_links_to_the_package_data():
    for top, inside in (
        ("templates", "sponge_fab/templates"),
        ("molds", "sponge_fab/molds"),
        ("validate/published.yaml", "sponge_fab/data/published.yaml"),
    ):
        assert (ROOT / top).is_symlink(), top
        assert (ROOT / top).resolve() == (ROOT / inside).resolve()


def test_package_data_is_read_through_importlib_resources():
    pkg = resources.files("sponge_fab")
    assert {"fdm-0.4", "resin"} <= set(profile_names())
    assert (pkg / "templates" / "gripper4x2.yaml").is_file() and (pkg / "data" / "published.yaml").is_file()
    declared = PYPROJECT["tool"]["setuptools"]["package-data"]["sponge_fab"]
    assert {"py.typed", "data/*.yaml", "molds/*.yaml", "templates/*.yaml"} <= set(declared)
    assert (pkg / "py.typed").is_file()
    # nothing in the library reaches outside the package for data
    for path in (ROOT / "sponge_fab").rglob("*.py"):
        text = path.read_text()
        assert "parents[1]" not in text and "parents[2]" not in text, path


# -- dependencies and version ---------------------------------------------------------------------


def _imported_top_level() -> set[str]:
    names = set()
    for path in (ROOT / "sponge_fab").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names if n in PROVIDERS}


def test_dependencies_are_what_the_code_imports():
    declared = {re.split(r"[<>=\[ ]", d)[0].lower() for d in PYPROJECT["project"]["dependencies"]}
    used = {PROVIDERS[n] for n in _imported_top_level()}
    assert "lxml" not in declared and "networkx" not in declared
    assert declared == used  # gmsh too: netgen meshes the FE decks, so nothing imports gmsh
    assert all(re.search(r">=\d", d) for d in PYPROJECT["project"]["dependencies"])  # lower bounds


# The compiled, API-unstable dependencies: a new major is tried before it is allowed (issue 33).
UPPER_BOUNDED = {"manifold3d", "cadquery", "cadquery-ocp", "ngsolve", "vtk", "cvxopt", "trimesh"}


def test_compiled_dependencies_stop_before_their_next_major():
    specs = {re.split(r"[<>=\[ ]", d)[0].lower(): d for d in PYPROJECT["project"]["dependencies"]}
    for name in UPPER_BOUNDED:
        assert re.search(r",\s*<\d", specs[name]), specs[name]
    assert "--durations=15" in PYPROJECT["tool"]["pytest"]["ini_options"]["addopts"]  # CI's log shows them


def test_constraints_pin_every_declared_dependency_inside_its_range():
    from packaging.requirements import Requirement

    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[re.sub(r"[-_.]+", "-", name).lower()] = version
    extras = PYPROJECT["project"]["optional-dependencies"]
    for spec in [*PYPROJECT["project"]["dependencies"], *extras["test"], *extras["sweep"]]:
        req = Requirement(spec)
        name = re.sub(r"[-_.]+", "-", req.name).lower()
        assert name in pins, f"constraints.txt does not pin {name}"
        assert req.specifier.contains(pins[name], prereleases=True), (spec, pins[name])


def test_constraints_pin_every_dependency():
    pins = dict(
        line.split("==")
        for line in (ROOT / "constraints.txt").read_text().splitlines()
        if "==" in line and not line.startswith("#")
    )
    pins = {k.lower().replace("_", "-"): v for k, v in pins.items()}
    for dep in PYPROJECT["project"]["dependencies"]:
        assert re.split(r"[<>=\[ ]", dep)[0].lower() in pins, dep


def test_one_version_source():
    assert "version" not in PYPROJECT["project"] and "version" in PYPROJECT["project"]["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "sponge_fab.__version__"}
    res = _cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"sponge-fab {sponge_fab.__version__}"


# -- the command line -----------------------------------------------------------------------------


@pytest.mark.parametrize("command", COMMANDS)
def test_help_is_click_style_with_an_example(command):
    res = CliRunner().invoke(app, [command, "--help"])
    assert res.exit_code == 0, res.output
    assert not re.search(r"<(bool|str|path|float|int|integer)[^>]*>", res.output), res.output
    assert "Example:" in res.output and "sponge-fab " in res.output.split("Example:")[1]


def test_choices_show_as_choices():
    out = CliRunner().invoke(app, ["build", "--help"]).output
    assert "--fidelity, --mesh [coarse|default|fine]" in out
    assert "[donnell|sanders]" in CliRunner().invoke(app, ["predict", "--help"]).output
    assert "[fdm-0.4|resin]" in CliRunner().invoke(app, ["molds", "--help"]).output


def test_help_and_predict_do_not_import_the_heavy_libraries():
    """Start-up: the CAD kernel, the FE solver and matplotlib load only in the commands that use
    them (timed in validate/bench_startup.py; here, what is imported)."""
    code = "\n".join(
        [
            "import sys, runpy",
            "sys.argv = ['sponge-fab', 'predict', 'templates/gripper4x2.yaml', '--json']",
            "try:",
            "    runpy.run_module('sponge_fab', run_name='__main__')",
            "except SystemExit:",
            "    pass",
            "heavy = ('OCP', 'cadquery', 'ngsolve', 'netgen', 'matplotlib', 'manifold3d', 'trimesh')",
            "print('HEAVY', [m for m in heavy if m in sys.modules])",
        ]
    )
    res = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert "HEAVY []" in res.stdout, res.stdout[-500:] + res.stderr[-2000:]
    assert json.loads(res.stdout[: res.stdout.rindex("HEAVY")])["design"] == "gripper4x2"


def test_templates_and_new(tmp_path):
    res = _cli("templates")
    assert res.returncode == 0 and {"gripper4x2", "fluidic2x1", "paper_L36"} <= {
        line.split()[0] for line in res.stdout.splitlines() if line.strip()
    }
    target = tmp_path / "my.yaml"
    res = _cli("new", "gripper4x2", "-o", str(target))
    assert res.returncode == 0, res.stderr
    assert target.read_text() == (resources.files("sponge_fab") / "templates" / "gripper4x2.yaml").read_text()
    assert stat.S_IMODE(target.stat().st_mode) == 0o644 & ~_umask()
    again = _cli("new", "gripper4x2", "-o", str(target))
    assert again.returncode == 2 and "exists" in again.stderr and "Traceback" not in again.stderr
    bad = _cli("new", "nope", "-o", str(tmp_path / "x.yaml"))
    assert bad.returncode == 2 and "gripper4x2" in bad.stderr and not (tmp_path / "x.yaml").exists()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_design_and_schedule_write_0644_into_build_by_default(tmp_path):
    src = ROOT / "templates" / "fluidic2x1.yaml"
    res = _cli("schedule", str(src), "--ratio", "20%", "--volume", "100", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for name in ("fluidic2x1_schedule.csv", "fluidic2x1_schedule.png"):
        path = tmp_path / "build" / name
        assert stat.S_IMODE(path.stat().st_mode) == 0o644 & ~_umask(), name
    res = _cli(
        "design",
        str(ROOT / "templates" / "gripper4x2.yaml"),
        "--target",
        "{rows: [0.94, 3.71]}",
        "-o",
        "build/g.yaml",
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    assert stat.S_IMODE((tmp_path / "build" / "g.yaml").stat().st_mode) == 0o644 & ~_umask()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["build"]  # nothing in the working folder


# -- the process profile model --------------------------------------------------------------------


def test_profile_is_a_frozen_validated_model():
    prof = load_profile("fdm-0.4")
    assert isinstance(prof, ProcessProfile) and prof.min_cast_wall_mm == 1.0
    with pytest.raises(Exception, match="frozen"):
        prof.min_cast_wall_mm = 0.1  # type: ignore[misc]
    assert prof.thin_walls({"a": 0.8, "b": 1.0, "c": 2.0}) == {"a": 0.8}
    with pytest.raises(DesignError, match="process 'nope': unknown; known: .*fdm-0.4"):
        load_profile("nope")


def test_a_broken_user_profile_is_refused_naming_the_key(tmp_path, monkeypatch):
    text = (resources.files("sponge_fab") / "molds" / "fdm-0.4.yaml").read_text()
    (tmp_path / "mine.yaml").write_text(
        text.replace("name: fdm-0.4", "name: mine").replace("clearance_mm: 0.25", "clearance_mm: -1")
    )
    (tmp_path / "typo.yaml").write_text(text.replace("name: fdm-0.4", "name: typo") + "clearence_mm: 0.2\n")
    monkeypatch.setenv(PROFILE_DIR_ENV, str(tmp_path))
    load_profile.cache_clear()
    try:
        assert {"mine", "typo", "fdm-0.4"} <= set(profile_names())
        with pytest.raises(DesignError, match=r"mine.yaml: clearance_mm = -1: .*greater than or equal to 0"):
            load_profile("mine")
        with pytest.raises(DesignError, match=r"typo.yaml: clearence_mm .*[Ee]xtra"):
            load_profile("typo")
    finally:
        load_profile.cache_clear()


# -- the Python API -------------------------------------------------------------------------------


def test_api_names_and_build_stays_the_function():
    import importlib

    importlib.import_module("sponge_fab.build")  # importing the pipeline's module ...
    assert callable(sponge_fab.build) and sponge_fab.build.__module__ == "sponge_fab.api"  # ... keeps it
    for name in ("load_design", "predict", "validate", "build", "BuildOptions", "BuildResult", "FEResult"):
        assert hasattr(sponge_fab, name), name
    design = sponge_fab.load_design(ROOT / "templates" / "gripper4x2.yaml")
    cells = sponge_fab.predict(design)
    assert len(cells) == 8 and cells[0].pcr_kpa == pytest.approx(0.927391, rel=1e-5)


def test_the_manifest_of_validate_and_inflate_needs_no_cad_kernel():
    """The FE benchmark against the session's start found validate and inflate 250 MB and 2 s
    heavier: their manifest's schema was read from export.manifest, which imports cadquery."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from sponge_fab.cli.app import command_manifest\n"
        "assert command_manifest('validate', 'x')['schema'].startswith('sponge-fab/manifest/')\n"
        "heavy = [m for m in ('cadquery', 'OCP', 'vtkmodules', 'ngsolve') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
