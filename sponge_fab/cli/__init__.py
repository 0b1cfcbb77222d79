"""Command-line interface: thin wrappers over the library, one module per command."""

import sponge_fab.cli.validate  # noqa: F401  (registers validate)
from sponge_fab.cli import analytical  # noqa: F401  (registers predict, map)
from sponge_fab.cli.app import app


def main() -> None:
    """Entry point of the ``sponge-fab`` console script."""
    app()
