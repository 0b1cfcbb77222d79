"""The output-folder rule: OUT is replaced only when it is new, empty, or an earlier sponge-fab
output recognised by its content; anything else is refused with one line and left byte-identical."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sponge_fab.design import design_from_dict, load_design
from sponge_fab.errors import DesignError
from sponge_fab.export import MANIFEST_NAME, check_output_dir, export_body, read_manifest

ROOT = Path(__file__).resolve().parents[1]
BASE = {
    "material": "elite-double-8",
    "rows": 1,
    "cols": 1,
    "d": 30,
    "R": 10,
    "L": 36,
    "t": 3,
    "a": 3,
    "h": 1.5,
}


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env_path = str(ROOT)
    return subprocess.run(
        [sys.executable, "-m", "sponge_fab", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"},
    )


def tree(folder: Path) -> dict[str, str]:
    """Every entry under ``folder``: file -> sha256, folder -> 'dir', link -> its target."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        if p.is_symlink():
            out[rel] = "-> " + str(p.readlink())
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def assert_refused_one_line(res: subprocess.CompletedProcess, *words: str) -> None:
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in lines[0], lines[0]


@pytest.fixture(scope="module")
def earlier(tmp_path_factory, templates) -> Path:
    """A real earlier output (body as STL only: quick)."""
    out = tmp_path_factory.mktemp("earlier") / "fluidic"
    export_body(load_design(templates / "fluidic2x1.yaml"), out, formats=("stl",))
    return out


def _copy(earlier: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "out"
    shutil.copytree(earlier, dst)
    return dst


# -- the three data-loss cases of issue 16 ------------------------------------------------------


def test_a_foreign_folder_with_a_file_named_manifest_json_is_refused(tmp_path, templates):
    web = tmp_path / "webapp"
    (web / "src").mkdir(parents=True)
    (web / "index.html").write_text("<html>my app</html>")
    (web / "src" / "app.js").write_text("console.log(1)")
    (web / MANIFEST_NAME).write_text(json.dumps({"name": "webapp", "icons": []}))
    before = tree(web)
    res = run_cli("build", templates / "gripper4x2.yaml", "-o", web, "--no-fe")
    assert_refused_one_line(res, str(web), "not a sponge-fab manifest")
    assert tree(web) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["webapp"]  # no temporary beside it


def test_an_output_folder_holding_the_design_file_is_refused(tmp_path, templates):
    w11 = tmp_path / "w11"
    w11.mkdir()
    shutil.copy(templates / "gripper4x2.yaml", w11 / "my_design.yaml")
    (w11 / "notes.txt").write_text("my notes")
    before = tree(w11)
    res = run_cli("build", w11 / "my_design.yaml", "-o", w11, "--no-fe")
    assert_refused_one_line(res, "holds the design file")
    assert tree(w11) == before
    for cmd in ("body", "molds"):
        assert_refused_one_line(run_cli(cmd, w11 / "my_design.yaml", "-o", w11), "holds the design file")
        assert tree(w11) == before


def test_the_design_file_inside_an_earlier_output_is_refused(earlier, tmp_path, templates):
    out = _copy(earlier, tmp_path)
    shutil.copy(templates / "fluidic2x1.yaml", out / "fluidic2x1.yaml")
    before = tree(out)
    with pytest.raises(DesignError, match="holds the design file"):
        check_output_dir(out, protect=[out / "fluidic2x1.yaml"])
    assert_refused_one_line(run_cli("body", out / "fluidic2x1.yaml", "-o", out), "holds the design file")
    assert tree(out) == before


@pytest.mark.parametrize(
    "name",
    [
        ".",
        "..",
        ".hidden",
        "a/b",
        "../up",
        "-rf",
        "tab\there",
        "esc\x1b",
        "x" * 101,
        "x" * 245,
        "",
        "a b",
        "nul\x00",
    ],
)
def test_unsafe_names_are_refused_at_validation(name, templates, tmp_path):
    with pytest.raises(DesignError, match="^design: name"):
        design_from_dict({**BASE, "name": name})


def test_a_dotted_name_runs_no_work_and_writes_nothing(tmp_path, templates):
    text = (templates / "gripper4x2.yaml").read_text().replace("name: gripper4x2", "name: '..'")
    design = tmp_path / "d.yaml"
    design.write_text(text)
    res = run_cli("build", design, "--no-fe", cwd=tmp_path)
    assert_refused_one_line(res, "name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.yaml"]


def test_names_up_to_100_characters_are_fine():
    data = {**BASE, "name": "a" * 100}
    assert design_from_dict(data).name == "a" * 100
    assert design_from_dict({**data, "name": "_v1.2-final"}).name == "_v1.2-final"


# -- recognising an earlier output by its content ----------------------------------------------


def test_the_manifest_lists_every_file_it_sits_beside(earlier):
    man = read_manifest(earlier)
    listed = {e["path"] for e in man["files"]}
    on_disk = {str(p.relative_to(earlier)) for p in earlier.rglob("*") if p.is_file()}
    assert listed == on_disk - {MANIFEST_NAME}
    for e in man["files"]:
        assert hashlib.sha256((earlier / e["path"]).read_bytes()).hexdigest() == e["sha256"]
        assert (earlier / e["path"]).stat().st_size == e["bytes"]


def test_an_earlier_output_is_replaced(earlier, tmp_path, templates):
    out = _copy(earlier, tmp_path)
    (out / "fluidic2x1_body.stl").unlink()  # a listed file that is gone is no reason to refuse
    check_output_dir(out)
    export_body(load_design(templates / "fluidic2x1.yaml"), out, formats=("stl",))
    assert tree(out) == tree(earlier)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize(
    "damage",
    [
        "extra_file",
        "extra_folder",
        "empty_folder",
        "symlink",
        "changed_file",
        "no_files_list",
        "foreign_schema",
        "bad_json",
        "path_escape",
        "manifest_is_folder",
    ],
)
def test_an_earlier_output_with_anything_unlisted_is_refused(damage, earlier, tmp_path):
    out = _copy(earlier, tmp_path)
    man = json.loads((out / MANIFEST_NAME).read_text())
    if damage == "extra_file":
        (out / "notes.txt").write_text("mine")
    elif damage == "extra_folder":
        (out / "photos").mkdir()
        (out / "photos" / "cast1.jpg").write_bytes(b"\xff\xd8")
    elif damage == "empty_folder":
        (out / "keep").mkdir()
    elif damage == "symlink":
        (out / "link").symlink_to(tmp_path)
    elif damage == "changed_file":
        with open(out / "fluidic2x1_body.stl", "ab") as f:
            f.write(b"edited")
    elif damage == "no_files_list":
        del man["files"]
    elif damage == "foreign_schema":
        man["schema"] = "someone-else/1"
    elif damage == "bad_json":
        (out / MANIFEST_NAME).write_bytes(b"\xff\xfe{")
    elif damage == "path_escape":
        man["files"].append({"path": "../out/x", "sha256": "0" * 64})
    elif damage == "manifest_is_folder":
        (out / MANIFEST_NAME).unlink()
        (out / MANIFEST_NAME).mkdir()
    if damage in ("no_files_list", "foreign_schema", "path_escape"):
        (out / MANIFEST_NAME).write_text(json.dumps(man))
    before = tree(out)
    with pytest.raises(DesignError, match=r"^-o .*nothing was touched\)$"):
        check_output_dir(out)
    assert tree(out) == before


def test_a_file_or_a_path_under_a_file_is_refused(tmp_path):
    (tmp_path / "f").write_text("x")
    for target in (tmp_path / "f", tmp_path / "f" / "sub"):
        with pytest.raises(DesignError):
            check_output_dir(target)
    assert (tmp_path / "f").read_text() == "x"


# -- issue 40: the rule at the swap, the manifest's own edits, read-only folders, the umask -------


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(".sfab-"))


def test_a_file_saved_into_a_new_out_while_the_command_runs_is_kept(tmp_path):
    """Issue 40 (1): the folder is checked again at the swap, not only at the start."""
    from sponge_fab.errors import StageError
    from sponge_fab.export.atomic import atomic_output_dir

    out = tmp_path / "out"
    with pytest.raises(StageError, match=r"not empty.*changed while the command ran.*not written"):
        with atomic_output_dir(out) as tmp:
            (tmp / "part.stl").write_text("solid")
            out.mkdir()  # the user, meanwhile
            (out / "notes.txt").write_text("my notes")
    assert tree(out) == {"notes.txt": hashlib.sha256(b"my notes").hexdigest()}
    assert _leftovers(out) == []


def test_a_file_saved_into_an_earlier_output_during_a_build_is_kept(
    earlier, tmp_path, templates, monkeypatch
):
    """Issue 40 (1), through the real pipeline: a stage that runs while the user saves a file and
    another command writes a folder into OUT; the build fails at the swap and keeps both."""
    import importlib

    from sponge_fab.build import BuildOptions, build
    from sponge_fab.errors import StageError

    build_mod = importlib.import_module("sponge_fab.build")
    out = _copy(earlier, tmp_path)

    def meanwhile(ctx):
        (out / "notes.txt").write_text("my notes")
        (out / "fe").mkdir()
        (out / "fe" / "fe_result.json").write_text("{}")

    stages = tuple((n, meanwhile if n == "report" else fn) for n, fn in build_mod.STAGES)
    monkeypatch.setattr(build_mod, "STAGES", stages)
    before = tree(out)
    with pytest.raises(StageError, match="changed while the command ran"):
        build(templates / "fluidic2x1.yaml", out, BuildOptions(fe=False))
    after = tree(out)
    assert after["notes.txt"] == hashlib.sha256(b"my notes").hexdigest() and "fe/fe_result.json" in after
    assert {k: v for k, v in after.items() if k in before} == before  # the earlier output as it was
    assert _leftovers(out) == []


def test_an_edited_manifest_is_not_an_earlier_output_any_more(earlier, tmp_path):
    """Issue 40 (4): the manifest carries the digest of its own content; a changed value is the
    user's edit and is kept, a re-indented file is still the same manifest."""
    out = _copy(earlier, tmp_path)
    data = json.loads((out / MANIFEST_NAME).read_text())
    (out / MANIFEST_NAME).write_text(json.dumps(data))  # re-indented only
    check_output_dir(out)
    data["design"]["name"] = "my-own-name"
    (out / MANIFEST_NAME).write_text(json.dumps(data, indent=2))
    before = tree(out)
    with pytest.raises(DesignError, match="manifest.json was changed since sponge-fab wrote it"):
        check_output_dir(out)
    res = run_cli("body", ROOT / "templates" / "fluidic2x1.yaml", "-o", out)
    assert_refused_one_line(res, "manifest.json was changed")
    assert tree(out) == before


def test_a_read_only_out_is_refused_and_nothing_is_left_beside_it(earlier, tmp_path):
    """Issue 40 (5): mode 555 says "keep this"; it is refused before any work (also for root)."""
    out = _copy(earlier, tmp_path)
    before = tree(out)
    out.chmod(0o555)
    try:
        res = run_cli("body", ROOT / "templates" / "fluidic2x1.yaml", "-o", out)
        assert_refused_one_line(res, "is read-only (mode 555)")
        assert tree(out) == before and _leftovers(out) == []
    finally:
        out.chmod(0o755)


def test_the_output_folder_follows_the_umask(tmp_path):
    """Issue 40 (10): with umask 077 OUT is 0700, like the files in it (it was forced to 0755)."""
    import os
    import stat

    from sponge_fab.export.atomic import atomic_output_dir

    out = tmp_path / "out"
    old = os.umask(0o077)
    try:
        with atomic_output_dir(out) as tmp:
            (tmp / "part.stl").write_text("solid")
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o700
    assert stat.S_IMODE((out / "part.stl").stat().st_mode) == 0o600


# -- issue 40: a single file is never replaced unless the user asks with --force -----------------


def _one_line(res, code: int, *words: str) -> None:
    assert res.exit_code == code, (res.exit_code, res.stderr, res.exception)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    for w in words:
        assert w in lines[0], lines[0]


FLUIDIC = ROOT / "templates" / "fluidic2x1.yaml"
SINGLE_FILE_COMMANDS = {  # name -> (arguments, the file they would replace)
    "design": (["design", "my.yaml", "--target", "1.0", "-o", "my.yaml"], "my.yaml"),
    "new": (["new", "gripper4x2", "-o", "my.yaml"], "my.yaml"),
    "map": (["map", "-o", "map.png"], "map.csv"),  # PNG + CSV: either one is kept
    "schedule": (["schedule", str(FLUIDIC), "--ratio", "0.2", "--volume", "1", "-o", "s.csv"], "s.png"),
}


@pytest.mark.parametrize("name", list(SINGLE_FILE_COMMANDS))
def test_an_existing_file_is_kept_unless_force(name, tmp_path, templates, monkeypatch):
    """Issue 40 (3): `design my.yaml -o my.yaml` replaced the hand-written file it read; every
    command that writes single files keeps an existing one, and replaces it only with --force."""
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    monkeypatch.chdir(tmp_path)
    (tmp_path / "my.yaml").write_text((templates / "gripper4x2.yaml").read_text() + "# my comment\n")
    args, kept = SINGLE_FILE_COMMANDS[name]
    if kept != "my.yaml":
        (tmp_path / kept).write_text("mine")
    before = tree(tmp_path)
    res = CliRunner().invoke(app, args)
    _one_line(res, 2, f"-o {kept}" if kept == "my.yaml" else kept, "exists and is kept", "--force")
    assert tree(tmp_path) == before
    res = CliRunner().invoke(app, [*args, "--force"])
    assert res.exit_code == 0, (res.stderr, res.exception)
    assert tree(tmp_path)[kept] != before[kept]


def test_design_into_a_folder_is_one_line(tmp_path, templates):
    """Issue 40 (8): `design -o .` gave a 40-line OSError traceback."""
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    res = CliRunner().invoke(
        app, ["design", str(templates / "gripper4x2.yaml"), "--target", "1", "-o", str(tmp_path)]
    )
    _one_line(res, 2, "is a folder")
    assert list(tmp_path.iterdir()) == []


def test_a_file_that_appears_while_the_command_runs_is_kept(tmp_path):
    """The single-file rule holds again at the move (a hard link never replaces)."""
    from sponge_fab.cli.app import write_files
    from sponge_fab.errors import StageError

    a, b = tmp_path / "a.csv", tmp_path / "a.png"

    def write_b(p: Path) -> None:
        p.write_text("new png")
        b.write_text("the user's")  # appears meanwhile

    with pytest.raises(StageError, match="appeared while the command ran"):
        write_files((a, lambda p: p.write_text("new csv")), (b, write_b))
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.png"] and b.read_text() == "the user's"


# -- issue 40 (2): inflate -o and validate -o follow the output rule ----------------------------


@pytest.mark.parametrize(
    ("command", "theirs"),
    [
        (["validate", "--fidelity", "coarse"], "fe_result.json"),
        (["inflate", "--periodic", "--cell", "0,1"], "pv.csv"),
        (["inflate"], "inflate.json"),
    ],
)
def test_validate_and_inflate_keep_a_users_files(command, theirs, tmp_path, templates):
    """They replaced a user's ``pv.csv``, ``inflate.json`` or ``fe_result.json`` in any existing
    folder. Now a folder that is not an earlier sponge-fab output is refused before any work."""
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    out = tmp_path / "out"
    out.mkdir()
    (out / theirs).write_text("the user's")
    before = tree(tmp_path)
    res = CliRunner().invoke(
        app, [command[0], str(templates / "fluidic2x1.yaml"), "-o", str(out), *command[1:]]
    )
    _one_line(res, 2, f"-o {out}", "not an earlier sponge-fab output")
    assert tree(tmp_path) == before


class _FakePath:
    """Stands in for the solver in :func:`sponge_fab.cli.inflate.inflate_cmd`: ``steps`` states
    through ``on_step`` (each a CSV row and a VTU, as the real writer does), then a result that
    ended as ``ending`` says: done, stopped (a step did not converge), interrupted, or an error."""

    def __init__(self, steps: int, ending: str = "done") -> None:
        self.steps, self.ending = steps, ending

    def inflate(self, design, on_step, **kwargs):
        from types import SimpleNamespace

        for k in range(self.steps):
            on_step(k, k, None)
        if self.ending == "error":
            raise RuntimeError("the solver broke")
        return SimpleNamespace(
            design=design.name,
            supports="periodic",
            dofs=10,
            points=list(range(self.steps)),
            pcr_kpa=None,
            stopped={"done": "", "stopped": "step 2 did not converge"}.get(self.ending, "interrupted"),
            interrupted=2 if self.ending == "interrupted" else None,
        )


class _FakeWriter:
    def __init__(self, out: Path) -> None:
        self.out, self.paths, self.rows = Path(out), [], []

    def __call__(self, k, point, problem) -> None:
        self.rows.append(str(k))
        (self.out / "pv_states").mkdir(exist_ok=True)
        (self.out / "pv_states" / f"step_{k:04d}.vtu").write_text(f"state {k}")
        (self.out / "pv.csv").write_text("\n".join(self.rows))
        self.paths = [self.out / "pv.csv", *sorted((self.out / "pv_states").iterdir())]


def _fake_summary(result, analytical_kpa, out_dir):
    (Path(out_dir) / "inflate.json").write_text(json.dumps({"steps": len(result.points)}))
    return [Path(out_dir) / "inflate.json"]


@pytest.fixture
def fake_inflate(monkeypatch):
    import sponge_fab.solve.inflate as solver
    import sponge_fab.solve.inflate_output as output

    def use(path: _FakePath) -> None:
        monkeypatch.setattr(solver, "inflate", path.inflate)
        monkeypatch.setattr(output, "PathWriter", _FakeWriter)
        monkeypatch.setattr(output, "write_summary", _fake_summary)
        monkeypatch.setattr(output, "result_dict", lambda result, kpa: {"steps": len(result.points)})

    return use


def test_inflate_replaces_its_earlier_output_whole(fake_inflate, tmp_path, templates):
    """Re-running ``inflate`` into the same folder kept the old run's ``step_*.vtu`` beside the new
    ones (11 files on disk, 2 in the .pvd). The states now go into a new folder that replaces OUT
    once the path has ended; while it runs, OUT is the earlier output, whole."""
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    out = tmp_path / "out"
    args = ["inflate", str(templates / "fluidic2x1.yaml"), "-o", str(out), "--json"]
    fake_inflate(_FakePath(5))
    assert CliRunner().invoke(app, args).exit_code == 0
    assert sorted(p.name for p in (out / "pv_states").iterdir()) == [f"step_{k:04d}.vtu" for k in range(5)]
    earlier = tree(out)
    seen_during: list[dict] = []
    path = _FakePath(2)
    run = path.inflate

    def watching(design, on_step, **kwargs):
        result = run(design, on_step, **kwargs)
        seen_during.append(tree(out))  # OUT while the new run is at its end, before the swap
        return result

    path.inflate = watching
    fake_inflate(path)
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, (res.stderr, res.exception)
    assert seen_during == [earlier]
    assert sorted(p.name for p in (out / "pv_states").iterdir()) == ["step_0000.vtu", "step_0001.vtu"]
    listed = {e["path"] for e in read_manifest(out)["files"]}
    assert listed == {p for p, kind in tree(out).items() if kind != "dir"} - {MANIFEST_NAME}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporaries left beside it


@pytest.mark.parametrize(("ending", "code"), [("stopped", 1), ("interrupted", 130)])
def test_a_path_that_ended_early_is_kept(ending, code, fake_inflate, tmp_path, templates):
    """A step that did not converge (exit 1), or Ctrl-C (exit 130), ends the path: what it computed
    replaces OUT, and the next run may replace it in turn (it is an earlier sponge-fab output)."""
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    out = tmp_path / "out"
    args = ["inflate", str(templates / "fluidic2x1.yaml"), "-o", str(out), "--json"]
    fake_inflate(_FakePath(3, ending))
    res = CliRunner().invoke(app, args)
    assert res.exit_code == code, (res.stderr, res.exception)
    assert (out / "pv.csv").read_text() == "0\n1\n2" and (out / "inflate.json").is_file()
    fake_inflate(_FakePath(1))
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (out / "pv.csv").read_text() == "0"


def test_a_failed_path_leaves_the_earlier_output(fake_inflate, tmp_path, templates):
    from typer.testing import CliRunner

    from sponge_fab.cli import app

    out = tmp_path / "out"
    args = ["inflate", str(templates / "fluidic2x1.yaml"), "-o", str(out), "--json"]
    fake_inflate(_FakePath(2))
    assert CliRunner().invoke(app, args).exit_code == 0
    before = tree(tmp_path)
    fake_inflate(_FakePath(4, "error"))
    res = CliRunner().invoke(app, args)
    assert isinstance(res.exception, RuntimeError)
    assert tree(tmp_path) == before
