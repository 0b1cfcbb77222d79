"""The progress helper: steps are shown as they start and end, nested steps indented; plain
timestamped lines when the stream is not a terminal, a rich display when it is."""

from __future__ import annotations

import io
import re

from sponge_fab import progress


def test_plain_lines_are_written_as_steps_happen():
    stream = io.StringIO()
    with progress.reporting(stream):
        with progress.step("outer"):
            assert stream.getvalue().splitlines()[-1].endswith("outer ...")  # before the work ends
            with progress.step("inner"):
                pass
    lines = stream.getvalue().splitlines()
    assert [re.sub(r"^\d\d:\d\d:\d\d  ", "", x) for x in lines][:3] == [
        "outer ...",
        "  inner ...",
        "  inner ... done 0.0 s",
    ]
    assert re.fullmatch(r"\d\d:\d\d:\d\d  outer \.\.\. done \d+\.\d s", lines[-1])


def test_no_reporter_no_output_and_rich_on_a_terminal(capsys):
    with progress.step("quiet"):
        pass
    assert capsys.readouterr().err == ""

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Tty()
    with progress.reporting(stream), progress.step("live step"):
        pass
    assert "live step" in stream.getvalue()
