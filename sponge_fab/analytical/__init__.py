"""Analytical stage: thin-shell buckling of one unit cell, per-cell predictions, design map."""

from sponge_fab.analytical.predict import CellPrediction, Group, actuation_groups, predict
from sponge_fab.analytical.shell import MODELS, Buckling, critical_pressure

__all__ = [
    "MODELS",
    "Buckling",
    "CellPrediction",
    "Group",
    "actuation_groups",
    "critical_pressure",
    "predict",
]
