"""A battery of bad design files, each run through ``predict``, ``build --no-fe`` and ``validate``:
every one is refused before any work with exit 2, exactly one line on stderr, no traceback, and
nothing written."""

from __future__ import annotations

import copy
import io
import json
import math
import signal
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from sponge_fab.cli import app
from sponge_fab.errors import DesignError

BASE = {
    "name": "bad",
    "description": "a test",
    "material": "elite-double-8",
    "rows": 2,
    "cols": 2,
    "d": 30,
    "R": 10,
    "L": 35,
    "t": 3,
    "a": 3,
    "h": 1.5,
    "inlet": {"side": "-x", "tube_od": 4, "offset": 0, "z": 0},
}
CUSTOM = {"E": 234, "nu": 0.45, "density": 1.05}


def with_(key: str, value) -> bytes:
    """BASE with ``key`` (dotted: inlet.z, material.E) set to ``value``, as YAML."""
    data = copy.deepcopy(BASE)
    *path, last = key.split(".")
    where = data
    for p in path:
        if p == "material" and not isinstance(where.get(p), dict):
            where[p] = dict(CUSTOM)
        where = where[p]
    where[last] = value
    return yaml.safe_dump(data, allow_unicode=True).encode()


def text(s: str) -> bytes:
    return s.encode()


GOOD = yaml.safe_dump(BASE)
# billion laughs: nine levels of nine-fold aliases, 9**9 values once expanded
BOMB = "lol_a: &a ['lol','lol','lol','lol','lol','lol','lol','lol','lol']\n" + "".join(
    f"lol_{c}: &{c} [{','.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)

# (case id, file content or a path, fragments the one line must hold)
CASES: list[tuple[str, bytes | str, list[str]]] = [
    *[
        (f"nan-{k}", with_(k, math.nan), [k.split(".")[-1], "finite"])
        for k in ("L", "d", "inlet.offset", "inlet.z", "material.E", "material.density", "R", "t")
    ],
    *[
        (f"inf-{k}", with_(k, sign * math.inf), [k.split(".")[-1]])
        for k, sign in (
            ("L", 1),
            ("d", -1),
            ("inlet.offset", 1),
            ("inlet.z", -1),
            ("material.E", 1),
            ("material.density", 1),
            ("a", 1),
            ("inlet.tube_od", 1),
        )
    ],
    *[(f"1e400-{k}", with_(k, "1e400"), [k.split(".")[-1], "finite"]) for k in ("L", "t", "h", "inlet.z")],
    *[(f"tiny-{k}", with_(k, 1e-300), [k.split(".")[-1]]) for k in ("t", "a", "inlet.tube_od", "h", "d")],
    *[(f"huge-{k}", with_(k, 1e300), [k.split(".")[-1]]) for k in ("t", "a", "inlet.tube_od", "h", "L")],
    ("huge-int-L", text(GOOD.replace("L: 35", "L: " + "9" * 400)), ["L", "finite"]),
    ("E-negative-kpa", with_("material.E", -234), ["E", "-234", "kPa"]),
    ("E-zero", with_("material.E", 0), ["E", "kPa"]),
    ("nu-half", with_("material.nu", 0.5), ["nu"]),
    ("density-zero", with_("material.density", 0), ["density"]),
    ("rows-float", with_("rows", 2.0), ["rows", "whole number"]),
    ("rows-string", with_("rows", "2"), ["rows", "whole number"]),
    ("rows-true", with_("rows", True), ["rows"]),
    ("cols-zero", with_("cols", 0), ["cols"]),
    ("cols-65", with_("cols", 65), ["cols"]),
    ("int-key", text(GOOD + "1: 2\n"), ["key 1", "not a name"]),
    ("duplicate-key", text(GOOD + "rows: 3\n"), ["rows", "twice"]),
    ("duplicate-nested", text(GOOD.replace("  side: -x\n", "  side: -x\n  side: +x\n")), ["side", "twice"]),
    ("unknown-key", with_("colour", "red"), ["colour", "unknown key"]),
    ("unknown-material", with_("material", "unobtainium"), ["material", "unobtainium"]),
    ("material-list", with_("material", [1, 2]), ["material"]),
    ("inlet-side", with_("inlet.side", "top"), ["inlet.side"]),
    ("inlet-scalar", with_("inlet", 5), ["inlet"]),
    ("inlet-unknown", with_("inlet.colour", 1), ["inlet.colour"]),
    ("process", with_("process", "laser"), ["process", "laser"]),
    ("h-text", with_("h", "abc"), ["h"]),
    ("h-matrix", with_("h", [[1, 1]]), ["h", "rows"]),
    ("h-flat", with_("h", [1.5, 1.5]), ["h", "ambiguous"]),
    ("h-ge-R", with_("h", 10), ["h", "radius"]),
    ("L-unit", with_("L", "5 furlongs"), ["L", "furlongs"]),
    ("L-too-short", with_("L", 1.5), ["L", "too short"]),
    ("name-dot", with_("name", "."), ["name"]),
    ("name-dotdot", with_("name", ".."), ["name"]),
    ("name-slash", with_("name", "a/b"), ["name"]),
    ("name-245", with_("name", "n" * 245), ["name", "245"]),
    ("name-esc", with_("name", "a\x1bb"), ["name"]),
    ("name-number", with_("name", 5), ["name"]),
    ("description-esc", with_("description", "grip\x1b[31mper"), ["description", "U+001B"]),
    ("description-1mb", with_("description", "x" * 1_000_000), ["description", "1000000"]),
    ("description-list", with_("description", ["a"]), ["description"]),
    ("list-document", text("- 1\n- 2\n"), ["mapping"]),
    ("scalar-document", text("42\n"), ["mapping"]),
    ("empty", b"", ["mapping"]),
    ("missing-key", text(GOOD.replace("R: 10\n", "")), ["missing", "R"]),
    ("bad-yaml", text(GOOD + "rows: [1, 2\n"), ["YAML"]),
    ("tab-indent", text(GOOD + "inlet:\n\tz: 1\n"), ["YAML"]),
    ("nul-bytes", text(GOOD + "\0\0\0"), ["NUL"]),
    ("binary", bytes(range(256)) * 4, ["UTF-8"]),
    ("utf16", GOOD.encode("utf-16"), ["UTF-8"]),
    ("deep-list", text("name: " + "[" * 100_000 + "]" * 100_000 + "\n"), ["deep"]),
    ("deep-map", text("name: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n"), ["deep"]),
    ("too-big", text(GOOD + "#" * (2 << 20) + "\n"), ["bytes"]),
    ("bomb-name", text(BOMB + GOOD.replace("name: bad", "name: *i")), ["alias"]),
    ("bomb-description", text(BOMB + GOOD.replace("description: a test", "description: *i")), ["alias"]),
    ("bomb-rows", text(BOMB + GOOD.replace("rows: 2", "rows: *i")), ["alias"]),
    ("small-bomb-h", text(BOMB.split("lol_e:")[0] + GOOD.replace("h: 1.5", "h: *d")), ["h"]),
    ("recursive-alias", text(GOOD.replace("h: 1.5", "h: &r [*r]")), ["alias"]),
    ("dev-zero", "/dev/zero", ["regular file"]),
    ("directory", "DIR", ["regular file"]),
    ("missing-file", "MISSING", ["cannot read"]),
]

COMMANDS = {
    "predict": lambda f, out: ["predict", f],
    "build": lambda f, out: ["build", f, "-o", out, "--no-fe"],
    "validate": lambda f, out: ["validate", f, "-o", out, "--fidelity", "coarse"],
    "inflate": lambda f, out: ["inflate", f, "-o", out, "--periodic"],
}


def test_the_battery_is_large_enough():
    assert len(CASES) >= 60 and len({c[0] for c in CASES}) == len(CASES)


def _design_path(tmp_path: Path, content: bytes | str) -> str:
    if isinstance(content, bytes):
        path = tmp_path / "in" / "design.yaml"
        path.parent.mkdir()
        path.write_bytes(content)
        return str(path)
    if content == "DIR":
        (tmp_path / "in").mkdir()
        return str(tmp_path / "in")
    if content == "MISSING":
        return str(tmp_path / "no_such.yaml")
    return content


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize(("case", "content", "fragments"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_in_one_line(case, content, fragments, command, tmp_path, monkeypatch):
    design = _design_path(tmp_path, content)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # a default output (build/<name>) would land here
    before = _tree(tmp_path)
    res = CliRunner().invoke(app, COMMANDS[command](design, str(work / "out")))
    assert res.exit_code == 2, (res.exit_code, res.stderr, res.exception)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr + res.stdout and res.stdout == ""
    assert len(lines[0]) < 400, lines[0]
    for frag in fragments:
        assert frag in lines[0], lines[0]
    assert _tree(tmp_path) == before  # nothing written


# -- issue 40: options that must be finite, in range, and refused in one line ---------------------


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["tolerance", "{design}", "--seed", "-1"], "--seed -1: must be a whole number from 0"),
        (
            ["inflate", "{design}", "-o", "{out}", "--to-volume", "inf"],
            "--to-volume inf: must be a positive number",
        ),
        (
            ["inflate", "{design}", "-o", "{out}", "--to-pressure", "nan"],
            "--to-pressure nan: must be a positive",
        ),
        (["schedule", "{fluidic}", "--ratio", "0.2", "--volume", "inf", "-o", "{out}.csv"], "--volume = inf"),
        (["schedule", "{fluidic}", "--ratio", "0.2", "--time", "inf", "-o", "{out}.csv"], "--time = inf"),
        (
            ["schedule", "{fluidic}", "--ratio", "0.2", "--volume", "1", "--time", "1", "-o", "{out}.csv"],
            "not both",
        ),
    ],
    ids=["seed", "to-volume-inf", "to-pressure-nan", "volume-inf", "time-inf", "volume-and-time"],
)
def test_numeric_options_are_finite_and_in_range(args, fragment, tmp_path, templates):
    """Issue 40 (8, 9, 10): `tolerance --seed -1` gave a numpy traceback, `inflate --to-volume inf`
    ran without end, `schedule --volume inf` wrote inf/nan times, and `--volume 1 --time 1` was
    told to give the batch size."""
    fill = {
        "design": str(templates / "gripper4x2.yaml"),
        "fluidic": str(templates / "fluidic2x1.yaml"),
        "out": str(tmp_path / "out"),
    }
    res = CliRunner().invoke(app, [a.format(**fill) for a in args])
    assert res.exit_code == 2, (res.exit_code, res.stderr, res.exception)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr and fragment in lines[0], res.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written


# -- issue 40 (10): a bad command line is one line too, not Click's usage block -------------------


def _main(args: list[str], capsys) -> tuple[int, str]:
    """Run the console script's entry point in-process (CliRunner bypasses it)."""
    import sponge_fab.cli as cli

    old = sys.argv
    sys.argv = ["sponge-fab", *args]
    try:
        with pytest.raises(SystemExit) as exc:
            cli.main()
    finally:
        sys.argv = old
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        import builtins

        from sponge_fab.cli import signals as cli_signals

        builtins.__import__ = cli_signals._plain_import
    return exc.value.code, capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (
            ["tolerance", "{design}", "--samples", "0"],
            "'--samples': Input should be greater than or equal to 10",
        ),
        (["map", "--points", "0"], "'--points'"),
        (["build", "{design}", "--bogus"], "No such option: --bogus"),
        (["predict"], "Missing argument 'DESIGN.yaml'"),
    ],
    ids=["samples-0", "points-0", "unknown-option", "missing-argument"],
)
def test_a_bad_command_line_is_one_line(args, fragment, templates, capsys, tmp_path, monkeypatch):
    """``--samples 0`` and ``--points 0`` got Click's four-line usage block."""
    monkeypatch.chdir(tmp_path)
    code, err = _main([a.format(design=templates / "gripper4x2.yaml") for a in args], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], err
    assert "--help" in lines[0] and "Usage:" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_failing_stage_is_not_reported_as_done(tmp_path, templates, monkeypatch):
    """The progress line of a stage that fails says so ("failed after"), not "done 0.0 s" just
    before its error."""
    from sponge_fab import progress

    stream = io.StringIO()
    with pytest.raises(RuntimeError), progress.reporting(stream, live=False), progress.step("the stage"):
        raise RuntimeError("broke")
    lines = stream.getvalue().splitlines()
    assert lines[0].endswith("the stage ...") and " the stage ... failed after 0.0 s" in lines[1]
    assert "done" not in stream.getvalue()


# -- issue 40 (9): a stated bound on the FE models' size, refused before the work -----------------

TINY = {**BASE, "rows": 1, "cols": 1, "d": 10, "R": 0.05, "L": 2, "h": 0.01, "inlet": {"tube_od": 0.01}}
LONG = {
    **BASE,
    "rows": 1,
    "cols": 6,
    "d": 4,
    "R": 1,
    "L": 400,
    "h": 0.3,
    "inlet": {"tube_od": 2, "side": "-y"},
}


def test_a_long_thin_array_is_refused_before_it_starts(tmp_path):
    """A 1 x 6 design with R 1 and L 400 ran `validate` past 400 s; its shell model at coarse has
    about 5.3 M unknowns (13.7 GB)."""
    design = tmp_path / "long.yaml"
    design.write_text(json.dumps({**LONG, "name": "long"}))
    res = CliRunner().invoke(
        app, ["validate", str(design), "-o", str(tmp_path / "out"), "--fidelity", "coarse"]
    )
    assert res.exit_code == 2 and "the shell FE model at fidelity 'coarse' has about 5," in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.yaml"]


@pytest.mark.parametrize(
    ("command", "model"),
    [
        (["validate", "{design}", "-o", "{out}", "--fidelity", "coarse"], "shell"),
        (["validate", "{design}", "-o", "{out}", "--model", "solid", "--fidelity", "coarse"], "solid"),
        (["inflate", "{design}", "-o", "{out}"], "solid"),
        (["inflate", "{design}", "-o", "{out}", "--periodic"], "solid"),
    ],
)
def test_a_model_beyond_the_size_bound_is_refused_before_it_starts(command, model, tmp_path, monkeypatch):
    """A tiny valid 1 x 1 cell (R 0.05, h 0.01) made `validate --fidelity coarse` assemble 10.9 M
    unknowns in about 13 GB. It is now refused in one line before NGSolve is imported, naming
    the count, the memory, the limit and the variable that changes it."""
    design = tmp_path / "tiny.yaml"
    design.write_text(json.dumps({**TINY, "name": "tiny"}))
    fill = {"design": str(design), "out": str(tmp_path / "out")}
    res = CliRunner().invoke(app, [a.format(**fill) for a in command])
    assert res.exit_code == 2, (res.stderr, res.exception)
    line = res.stderr.strip()
    assert (
        "\n" not in line and f"the {model} FE model" in line and "unknowns (estimated before meshing)" in line
    )
    assert "GB" in line and "SPONGE_FAB_MAX_UNKNOWNS=N" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.yaml"]


def test_the_size_bound_is_the_users_to_change(tmp_path, templates, monkeypatch):
    """The limit comes from SPONGE_FAB_MAX_UNKNOWNS (a bad value is one line too); the memory
    bound from SPONGE_FAB_MAX_MEMORY_GB. The exact count, after meshing, is checked too."""
    from sponge_fab.design import load_design
    from sponge_fab.mesh import budget

    design = load_design(templates / "fluidic2x1.yaml")
    est = budget.check_size(design, "shell", "coarse")  # within the default bound
    monkeypatch.setenv(budget.ENV, str(est - 1))
    with pytest.raises(DesignError, match=f"above the limit of {est - 1:,} unknowns"):
        budget.check_size(design, "shell", "coarse")
    with pytest.raises(DesignError, match=r"has 5,000,000 unknowns and would need about 12\.9 GB"):
        budget.check_size(design, "shell", "coarse", exact=5_000_000)
    monkeypatch.setenv(budget.ENV, "lots")
    with pytest.raises(DesignError, match="SPONGE_FAB_MAX_UNKNOWNS = 'lots': must be a positive number"):
        budget.check_size(design, "shell", "coarse")
    monkeypatch.delenv(budget.ENV)
    monkeypatch.setenv(budget.MEMORY_ENV, "0.5")
    with pytest.raises(
        DesignError,
        match=r"above the 0\.5 GB this machine allows \(raise it with SPONGE_FAB_MAX_MEMORY_GB=GB\)",
    ):
        budget.check_size(design, "solid", "coarse")
