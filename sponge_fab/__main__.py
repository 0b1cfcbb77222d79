"""``python -m sponge_fab`` runs the command-line interface."""

from sponge_fab.cli import main

main()
