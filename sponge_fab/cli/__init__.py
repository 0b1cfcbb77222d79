"""Command-line interface: thin wrappers over the library, one module per command.

Each module registers its commands on the one typer app; heavy libraries (CAD kernel, NGSolve)
are imported inside the commands so that ``--help`` and ``predict`` start fast.
"""

from sponge_fab.cli import analytical as _analytical  # noqa: F401  (predict, map)
from sponge_fab.cli import body as _body  # noqa: F401  (body)
from sponge_fab.cli import build as _build  # noqa: F401  (build)
from sponge_fab.cli import export_fe as _export_fe  # noqa: F401  (export-fe)
from sponge_fab.cli import molds as _molds  # noqa: F401  (molds)
from sponge_fab.cli import planning as _planning  # noqa: F401  (design, schedule)
from sponge_fab.cli import validate as _validate  # noqa: F401  (validate)
from sponge_fab.cli.app import app


def main() -> None:
    """Entry point of the ``sponge-fab`` console script."""
    app()
