"""Progress of long runs, shown as it happens: one small helper every stage uses.

Library code marks its steps with ``with progress.step("assemble K0"): ...``; that costs nothing
unless a caller (the CLI) has opened ``with progress.reporting(): ...``. Then each step is shown
when it starts and when it ends, nested steps indented under their parent:

* on a terminal, as a rich live display (spinner, elapsed time per step);
* otherwise (piped, CI, a log file), as plain timestamped lines, flushed at once, e.g.
  ``04:31:02  fe: assemble stiffness K0 (26469 dofs) ...`` and ``... done 1.2 s``.

Progress goes to stderr, so ``--json`` on stdout stays clean.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO, Protocol

from sponge_fab import interrupts


class _Reporter(Protocol):
    def start(self, label: str, depth: int) -> object: ...
    def done(self, token: object, label: str, depth: int, seconds: float, outcome: str = "done") -> None: ...
    def note(self, text: str, depth: int) -> None: ...
    def close(self) -> None: ...


_active: list[_Reporter] = []
_depth: list[int] = [0]


@contextmanager
def step(label: str) -> Iterator[None]:
    """Report ``label`` when the block starts and when it ends (with its wall time). A Ctrl-C that
    a library swallowed during the steps before stops the work here (:mod:`sponge_fab.interrupts`)."""
    interrupts.deliver_lost()
    if not _active:
        yield
        return
    rep, depth = _active[-1], _depth[0]
    token = rep.start(label, depth)
    t0 = time.perf_counter()
    _depth[0] += 1
    outcome = "done"
    try:
        yield
    except KeyboardInterrupt:
        outcome = "interrupted after"
        raise
    except BaseException:
        outcome = "failed after"  # not "done": the error follows
        raise
    finally:
        _depth[0] -= 1
        rep.done(token, label, depth, time.perf_counter() - t0, outcome)


def note(text: str) -> None:
    """Show ``text`` as a finished line under the current step (a reading such as a step's
    pressure); nothing unless a caller is reporting."""
    if _active:
        _active[-1].note(text, _depth[0])


@contextmanager
def reporting(stream: IO[str] | None = None, live: bool | None = None) -> Iterator[None]:
    """Show the steps run inside this block on ``stream`` (default: stderr); ``live`` forces the
    rich display (True) or plain lines (False); by default rich only on a terminal."""
    stream = stream if stream is not None else sys.stderr
    if live is None:
        live = bool(getattr(stream, "isatty", lambda: False)())
    rep: _Reporter = _Rich(stream) if live else _Plain(stream)
    _active.append(rep)
    try:
        yield
    finally:
        _active.pop()
        rep.close()


class _Plain:
    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream

    def _line(self, text: str) -> None:
        self.stream.write(f"{time.strftime('%H:%M:%S')}  {text}\n")
        self.stream.flush()

    def start(self, label: str, depth: int) -> object:
        self._line(f"{'  ' * depth}{label} ...")
        return None

    def done(self, token: object, label: str, depth: int, seconds: float, outcome: str = "done") -> None:
        self._line(f"{'  ' * depth}{label} ... {outcome} {seconds:.1f} s")

    def note(self, text: str, depth: int) -> None:
        self._line(f"{'  ' * depth}{text}")

    def close(self) -> None:
        pass


class _Rich:
    def __init__(self, stream: IO[str]) -> None:
        from rich.console import Console
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        self.progress = Progress(
            SpinnerColumn(),
            TextColumn("{task.description}"),
            TimeElapsedColumn(),
            console=Console(file=stream),
            transient=False,
        )
        self.progress.start()

    def start(self, label: str, depth: int) -> object:
        return self.progress.add_task(f"{'  ' * depth}{label}", total=None)

    def done(self, token: object, label: str, depth: int, seconds: float, outcome: str = "done") -> None:
        if outcome != "done":  # the spinner stops where it was, the line says why
            self.progress.update(token, description=f"{'  ' * depth}{label} ({outcome.split()[0]})")  # type: ignore[arg-type]
            self.progress.stop_task(token)  # type: ignore[arg-type]
            return
        self.progress.update(token, total=1, completed=1)  # type: ignore[arg-type]

    def note(self, text: str, depth: int) -> None:
        self.progress.add_task(f"{'  ' * depth}{text}", total=1, completed=1)

    def close(self) -> None:
        self.progress.stop()
