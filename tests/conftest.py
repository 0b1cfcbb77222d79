"""Shared fixtures, and a terminal section where physics tests report their figures."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = ROOT / "sponge_fab" / "templates"  # ROOT / "templates" links here
_FIGURES = pytest.StashKey[list]()


def pytest_configure(config):
    config.stash[_FIGURES] = []


def pytest_terminal_summary(terminalreporter, config):
    lines = config.stash.get(_FIGURES, [])
    if lines:
        terminalreporter.section("sponge-fab figures")
        for line in lines:
            terminalreporter.write_line(line)


@pytest.fixture
def report(request):
    """Call ``report(line)`` to print a measured figure in the run's 'sponge-fab figures' section."""
    return request.config.stash[_FIGURES].append


@pytest.fixture(scope="session")
def published() -> dict:
    """The published reference values the library reads (sponge_fab/data/published.yaml)."""
    return yaml.safe_load((ROOT / "sponge_fab" / "data" / "published.yaml").read_text())


@pytest.fixture(scope="session")
def templates() -> Path:
    return TEMPLATES
