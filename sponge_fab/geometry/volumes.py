"""Closed-form volumes of the body and its cavity (mm^3), and the derived design figures.

These are the reference every built or exported shape is checked against:

* cavity = L * (cols*d * rows*d - sum_ij pi (R + h_ij/2)^2)
* body   = walled block - cavity - pores through both plates - bore through the wall + fitting
  where a pore is pi (R - h_ij/2)^2 (L + 2t) and the bore pi (bore_d/2)^2 a.
"""

from __future__ import annotations

import math

from sponge_fab.design import Design
from sponge_fab.geometry.inlet import fitting_volume
from sponge_fab.geometry.layout import array_size, pores

G_PER_MM3_PER_G_CM3 = 1e-3  # 1 g/cm^3 = 1e-3 g/mm^3


def cavity_volume_mm3(design: Design) -> float:
    """Air volume (mm^3) between the plates that is not cylinder wall (the bore not included)."""
    wx, wy = array_size(design)
    return design.L * (wx * wy - sum(math.pi * p.r_out**2 for p in pores(design)))


def block_volume_mm3(design: Design) -> float:
    """Volume (mm^3) of the walled block's outer box (no pores, cavity or inlet)."""
    x, y, z = design.outer_size
    return x * y * z


def body_volume_mm3(design: Design) -> float:
    """Elastomer volume (mm^3) of the whole body, inlet fitting included."""
    height = design.L + 2 * design.t
    pore_vol = sum(math.pi * p.r_in**2 * height for p in pores(design))
    bore_vol = math.pi * (design.inlet.bore_d / 2) ** 2 * design.a
    return block_volume_mm3(design) - cavity_volume_mm3(design) - pore_vol - bore_vol + fitting_volume(design)


def derived(design: Design) -> dict[str, float]:
    """The design's derived figures (the manifest's ``derived``): volumes (mm^3), elastomer mass
    (g), porosity, and the ratios R/L, h/R (min and max over the cells), d/R."""
    hs = [h for row in design.h for h in row]
    body = body_volume_mm3(design)
    return {
        "body_volume_mm3": body,
        "cavity_volume_mm3": cavity_volume_mm3(design),
        "elastomer_mass_g": body * design.material.density_g_cm3 * G_PER_MM3_PER_G_CM3,
        "porosity": design.porosity,
        "R_over_L": design.R / design.L,
        "h_over_R_min": min(hs) / design.R,
        "h_over_R_max": max(hs) / design.R,
        "d_over_R": design.d / design.R,
    }
