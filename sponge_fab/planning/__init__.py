"""Planning stage: pressure windows for selective actuation, inverse design of wall thickness,
and two-fluid mixing schedules. Reads the design and the analytical model; writes nothing back."""

from sponge_fab.planning.margin import Margin, model_margin
from sponge_fab.planning.windows import Band, Hold, Window, WindowPlan, pressure_windows

__all__ = ["Band", "Hold", "Margin", "Window", "WindowPlan", "model_margin", "pressure_windows"]
