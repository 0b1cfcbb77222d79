"""Command-line interface: thin wrappers over the library, one module per command."""

import sponge_fab.cli.planning  # noqa: F401  (registers design, schedule)
from sponge_fab.cli import analytical  # noqa: F401  (registers predict, map)
from sponge_fab.cli import body as _body  # noqa: F401  (registers body)
from sponge_fab.cli import molds as _molds  # noqa: F401  (registers molds)
from sponge_fab.cli.app import app


def main() -> None:
    """Entry point of the ``sponge-fab`` console script."""
    app()
