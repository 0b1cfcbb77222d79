"""Signals and leftovers: SIGTERM like Ctrl-C, no traceback at start-up, no 'interrupted' once the
output is in place, stale temporaries of killed runs cleaned up, links and long names, and no
parent folders left behind by a failed run."""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

import sponge_fab.cli.body as body_cli
from sponge_fab import interrupts
from sponge_fab.cli import app, signals
from sponge_fab.design import load_design
from sponge_fab.errors import DesignError
from sponge_fab.export import atomic_output_dir, export_body
from sponge_fab.export.atomic import _tag, clean_stale_temporaries

ROOT = Path(__file__).resolve().parents[1]


def tree(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def fluidic(templates):
    return load_design(templates / "fluidic2x1.yaml")


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporaries_of_killed_runs_are_cleaned_and_nothing_else(fluidic, tmp_path):
    out = tmp_path / "out"
    export_body(fluidic, out, formats=("stl",))
    tag, dead = _tag(out), _dead_pid()
    stale = [f".sfab-{tag}-{dead}-abc_12.partial", ".out.k2j4_x9q.partial", ".out.zz11aa22.old"]
    kept = [
        f".sfab-{tag}-{os.getpid()}-live.partial",  # a run that is still going
        f".sfab-{_tag(tmp_path / 'other')}-{dead}-abc.partial",  # another OUT's
        ".out.notes",
        "out.partial",
        ".sfab-notes.partial",
    ]  # not our names
    for name in stale + kept:
        (tmp_path / name).mkdir()
        (tmp_path / name / "f").write_text("x")
    export_body(fluidic, out, formats=("stl",))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", *kept])


def test_a_swap_killed_half_way_gets_the_earlier_output_back(fluidic, tmp_path):
    out = tmp_path / "out"
    export_body(fluidic, out, formats=("stl",))
    before = tree(out)
    old = tmp_path / f".sfab-{_tag(out)}-{_dead_pid()}-abcdefgh.old"
    os.replace(out, old)  # what a SIGKILL between the two renames of a plain swap leaves
    (tmp_path / f".sfab-{_tag(out)}-{_dead_pid()}-abcdefgh.partial").mkdir()
    clean_stale_temporaries(out)
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_output_link_is_refused_and_left_alone(fluidic, tmp_path):
    target = tmp_path / "real"
    export_body(fluidic, target, formats=("stl",))
    before = tree(target)
    link = tmp_path / "link"
    link.symlink_to(target)
    with pytest.raises(DesignError, match="symbolic link"):
        export_body(fluidic, link, formats=("stl",))
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert tree(target) == before and sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]


def test_a_250_character_output_name_works(fluidic, tmp_path):
    out = tmp_path / ("o" * 250)
    export_body(fluidic, out, formats=("stl",))
    export_body(fluidic, out, formats=("stl",))  # and is replaced
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_a_failed_run_leaves_no_parent_folders_it_made(tmp_path):
    (tmp_path / "kept").mkdir()
    with pytest.raises(RuntimeError), atomic_output_dir(tmp_path / "kept" / "a" / "b" / "out") as tmp:
        (tmp / "x").write_text("x")
        raise RuntimeError("a stage failed")
    assert [p.name for p in tmp_path.rglob("*")] == ["kept"]


def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    out = tmp_path / "out"
    previous = {s: signal.getsignal(s) for s in signals.HANDLED}
    signals.ready()
    try:
        with pytest.raises(signals.Terminated), atomic_output_dir(out) as tmp:
            (tmp / "x").write_text("x")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler raises before this ends
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_after_the_swap_is_not_reported_as_interrupted(templates, tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(body_cli.console, "print", interrupted)  # Ctrl-C while the summary prints
    res = CliRunner().invoke(app, ["body", str(templates / "fluidic2x1.yaml"), "-o", str(tmp_path / "o")])
    assert res.exit_code == 0 and "interrupted" not in res.stderr and "complete" in res.stderr
    assert (tmp_path / "o" / "manifest.json").is_file()


def test_an_interrupt_before_the_swap_is(templates, tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(body_cli, "export_body", interrupted, raising=False)
    import sponge_fab.export as export

    monkeypatch.setattr(export, "export_body", interrupted)
    res = CliRunner().invoke(app, ["body", str(templates / "fluidic2x1.yaml"), "-o", str(tmp_path / "o")])
    assert res.exit_code == 130 and res.stderr == "interrupted\n"


def _before_the_handlers(err: str) -> bool:
    """A traceback that never got past the lines leading to the start-up handlers
    (``sponge_fab.cli.signals.quiet_until_ready``): the package's own import, ``__main__``, the
    signal module, or the CLI package at its ``import signals`` line. Nothing of ours could handle
    the signal yet; a signal after the handlers never gives a traceback (it exits quietly)."""
    frames = re.findall(r'File "([^"]+)", line \d+, in [^\n]*\n *([^\n]*)', err)
    for path, code in frames:
        if "sponge_fab" not in path:
            continue  # runpy and importlib machinery
        if path.endswith(
            (
                "sponge_fab/__init__.py",
                "sponge_fab/_lazy.py",
                "sponge_fab/__main__.py",
                "sponge_fab/cli/signals.py",
            )
        ):
            continue
        lead_in = "import signals" in code or "quiet_until" in code
        if path.endswith("sponge_fab/cli/__init__.py") and lead_in:
            continue
        return False
    return True


@pytest.mark.parametrize("delay", [0.05, 0.5, 1.5])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_start_up_gives_no_traceback(delay, sig, templates):
    proc = subprocess.Popen(
        [sys.executable, "-m", "sponge_fab", "predict", str(templates / "fluidic2x1.yaml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if "init_import_site" in err:  # the signal came while Python itself started, before any of ours
        pytest.skip("signal arrived during the interpreter's own start-up (site import)")
    if "Traceback" in err and _before_the_handlers(err):
        pytest.skip("signal arrived while the package imported the CLI's signal module (before any handler)")
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    if proc.returncode != 0:  # it may also have finished before the signal came
        quiet_kill = proc.returncode == -sig and err == ""  # SIGTERM before our handler: killed quietly
        assert quiet_kill or (proc.returncode == 128 + sig and err.strip() == "interrupted"), (
            proc.returncode,
            err,
        )


def test_an_interrupt_that_surfaces_as_another_error_is_reported_as_interrupted(
    templates, tmp_path, monkeypatch
):
    """Ctrl-C while a C extension (OCP) loads comes out as ImportError: still 'interrupted'."""
    import sponge_fab.export as export

    def import_interrupted(*args, **kwargs):
        interrupts._received.append(signal.SIGINT)
        raise ImportError("initialization failed")

    monkeypatch.setattr(export, "export_body", import_interrupted)
    monkeypatch.setattr(interrupts, "_received", [])  # a fresh record of signals, none reported yet
    monkeypatch.setattr(interrupts, "_reported_upto", [0])
    res = CliRunner().invoke(app, ["body", str(templates / "fluidic2x1.yaml"), "-o", str(tmp_path / "o")])
    assert res.exit_code == 130 and res.stderr == "interrupted\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_argument_parsing_is_reported(sig, monkeypatch, capsys):
    """Typer turns a KeyboardInterrupt outside a command (while it parses the arguments) into a
    silent exit 130 (a return value of 130 in the entry point's non-standalone mode), whatever the
    signal. The entry point reports it as any other interrupt:
    ``interrupted`` on stderr and exit 128 + the signal's number (143 for SIGTERM, not 130)."""
    import sponge_fab.cli as cli

    def typer_parsing(standalone_mode: bool = True) -> int:  # what typer.core does around its parser
        try:
            os.kill(os.getpid(), sig)
            time.sleep(5)  # the handler raises at once
        except KeyboardInterrupt:
            if standalone_mode:
                raise SystemExit(130) from None
            return 130
        return 0

    def exit_after_a_signal(code: int):  # the real one ends the process at once (os._exit)
        raise SystemExit(code)

    previous = {s: signal.getsignal(s) for s in signals.HANDLED}
    monkeypatch.setattr(cli, "app", typer_parsing)
    monkeypatch.setattr(cli, "_exit_after_a_signal", exit_after_a_signal)
    try:
        with pytest.raises(SystemExit) as exc:
            cli.main()
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    assert exc.value.code == 128 + sig
    assert capsys.readouterr().err == "interrupted\n"


@pytest.mark.parametrize("by_another_thread", [False, True])
def test_a_held_signal_arrives_right_after_the_block(by_another_thread):
    """interrupts.held: Ctrl-C inside the block (sent to this thread, or received by another one,
    as NGSolve's worker threads may) raises only once the block is done, to the handler of before.
    The other thread is started before the block, so it does not inherit a signal mask set there:
    a mask in this thread alone (the first version) lets its signal through inside the block."""
    import threading

    from sponge_fab import interrupts

    go = threading.Event()

    def send() -> None:
        go.wait()
        signal.pthread_kill(threading.get_ident(), signal.SIGINT)  # to the thread that runs this

    worker = threading.Thread(target=send)
    if by_another_thread:
        worker.start()
    done = []
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # importing the CLI set its own
    try:
        with pytest.raises(KeyboardInterrupt):
            with interrupts.held():
                go.set()
                if by_another_thread:
                    worker.join()
                else:
                    send()
                time.sleep(0.2)  # a handler would have run by now
                done.append("block")
            done.append("after")
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert done == ["block"]


@pytest.fixture
def cli_handlers():
    """The command line's handlers (:func:`signals.ready`) for one test, and the ones of before
    (pytest's, and the plain ``__import__``) back after it."""
    import builtins

    previous = {s: signal.getsignal(s) for s in signals.HANDLED}
    plain = builtins.__import__
    signals.ready()
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        builtins.__import__ = plain


def test_a_signal_during_a_compiled_import_acts_once_the_import_is_done(cli_handlers, tmp_path, monkeypatch):
    """Issue 40 (6): Ctrl-C while cadquery imported VTK's extension modules segfaulted the build
    (exit 139, 4 of 24 tries at 1.5-2.0 s; ``validate/kill_test.py`` gives the real runs). The
    imports of compiled libraries now run with the signals held: the KeyboardInterrupt comes from
    the import statement once the module is whole. Here a stand-in module sends itself the signal
    half-way through its own import."""
    (tmp_path / "slow_extension.py").write_text(
        "import os, signal, time\nos.kill(os.getpid(), signal.SIGINT)\ntime.sleep(0.3)\nWHOLE = True\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(signals, "COMPILED", signals.COMPILED | {"slow_extension"})
    monkeypatch.delitem(sys.modules, "slow_extension", raising=False)
    with pytest.raises(KeyboardInterrupt):
        import slow_extension  # noqa: F401
    assert sys.modules["slow_extension"].WHOLE is True
    interrupts.mark_reported()


def test_a_signal_that_a_library_swallows_still_stops_the_command(
    cli_handlers, templates, tmp_path, monkeypatch
):
    """Issue 40 (6): in 3 of 42 tries the signal was lost and the build replaced OUT (trimesh's
    optional imports catch ``BaseException``). A signal that reached the handler but not the
    command is raised again before the output is swapped in: exit 130, nothing written."""
    import sponge_fab.export as export

    real = export.export_body

    def swallowing(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2)  # the handler raises KeyboardInterrupt here...
        except BaseException:
            pass  # ...and a library catches it, as trimesh does
        return real(*args, **kwargs)

    monkeypatch.setattr(export, "export_body", swallowing)
    res = CliRunner().invoke(app, ["body", str(templates / "fluidic2x1.yaml"), "-o", str(tmp_path / "o")])
    assert res.exit_code == 130 and res.stderr == "interrupted\n", (res.stderr, res.exception)
    assert list(tmp_path.iterdir()) == []


def test_a_swallowed_signal_stops_the_work_at_the_next_step(cli_handlers, monkeypatch):
    """Between stages: the next ``progress.step`` raises it, so the work does not run on to the end."""
    from sponge_fab import interrupts, progress

    done = []
    with pytest.raises(KeyboardInterrupt), interrupts.command():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(2)
        except BaseException:
            pass
        with progress.step("the next stage"):
            done.append("ran")
    assert done == []
    interrupts.mark_reported()


def test_outside_a_command_a_swallowed_signal_is_left_to_the_caller(cli_handlers):
    """Library use (no command running): :func:`interrupts.deliver_lost` does nothing."""
    from sponge_fab import interrupts, progress

    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2)
    except BaseException:
        pass
    with progress.step("a step"):
        pass
    interrupts.mark_reported()


def test_an_interrupted_command_exits_130_even_when_a_c_extension_saw_the_interrupt(templates, tmp_path):
    """A C extension that ran Python code while the KeyboardInterrupt was raised leaves CPython's
    "unhandled KeyboardInterrupt" flag set, and the interpreter killed itself with SIGINT after
    the command had reported it (status -2, 2 of 40 kill-test runs). The flag is set here by hand
    (as that extension did); the command still exits 130 with one line."""
    script = (
        "import ctypes, os, signal, sys\n"
        "import sponge_fab.export as export\n"
        "def interrupted(*a, **k):\n"
        "    ctypes.c_int.in_dll(ctypes.pythonapi, '_Py_UnhandledKeyboardInterrupt').value = 1\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    signal.pause()\n"
        "export.export_body = interrupted\n"
        "from sponge_fab.cli import main\n"
        f"sys.argv = ['sponge-fab', 'body', {str(templates / 'fluidic2x1.yaml')!r}, "
        f"'-o', {str(tmp_path / 'o')!r}]\n"
        "main()\n"
    )
    (tmp_path / "run_body.py").write_text(script)  # run as `python -m` runs sponge_fab, which
    proc = subprocess.run(  # checks the flag at its exit (a script run with -c or by path does not)
        [sys.executable, "-m", "run_body"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{tmp_path}"},
        timeout=120,
    )
    assert (proc.returncode, proc.stderr) == (130, "interrupted\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run_body.py"]
