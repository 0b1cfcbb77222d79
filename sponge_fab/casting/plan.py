"""The casting plan: closed-form volumes of the poured regions, elastomer to mix, and the steps.

Amounts: each pour's volume plus what fills its spout and vents, times ``1 + waste_margin``
(profile key; 15 % covers what stays in the cup, on the stirrer and in the degassing froth),
and never less than ``min_batch_g`` (small batches mix badly). Grams use the design material's
density.
"""

from __future__ import annotations

import math

from sponge_fab.casting.model import MoldSet, Pour
from sponge_fab.design import Design
from sponge_fab.geometry.layout import array_size, pores
from sponge_fab.geometry.volumes import body_volume_mm3
from sponge_fab.profiles import ProcessProfile

MM3_PER_ML = 1000.0


def top_plate_volume_mm3(design: Design) -> float:
    """Elastomer volume (mm^3) of the top plate: the walled outline times t, less the pores."""
    x, y, _ = design.outer_size
    return design.t * (x * y - sum(math.pi * p.r_in**2 for p in pores(design)))


def tray_volume_mm3(design: Design) -> float:
    """Elastomer volume (mm^3) of the tray: the body without its top plate."""
    return body_volume_mm3(design) - top_plate_volume_mm3(design)


def joint_area_mm2(design: Design) -> float:
    """Area (mm^2) of the tray's open face that is bonded to the top plate: the side walls' tops
    and the cylinder walls' tops."""
    x, y, _ = design.outer_size
    wx, wy = array_size(design)
    return x * y - wx * wy + sum(math.pi * (p.r_out**2 - p.r_in**2) for p in pores(design))


def mix(pour: Pour, design: Design, profile: ProcessProfile) -> dict[str, float]:
    """Elastomer to mix for one pour: volume (mL) and mass (g), with the waste margin applied."""
    waste = profile.waste_margin
    min_g = profile.min_batch_g
    rho = design.material.density_g_cm3
    need_ml = (pour.nominal_volume_mm3 + pour.sprue_mm3) / MM3_PER_ML
    mix_ml = max(need_ml * (1 + waste), min_g / rho)
    return {"fill_ml": need_ml, "waste_margin": waste, "mix_ml": mix_ml, "mix_g": mix_ml * rho}


def steps(design: Design, molds: MoldSet) -> list[str]:
    """The casting steps, in order, as short imperative sentences."""
    prof = molds.profile
    amounts = {p.name: mix(p, design, prof) for p in molds.pours}
    lay = molds.info["tray"]
    bolt_len = math.ceil(lay.z_top - lay.z_bottom + 8)
    mat = design.material.name
    out = [
        f"Print the four parts flat on the bed as written (no supports; {prof.label}, "
        f"{prof.layer_height_mm:g} mm layers).",
    ]
    if prof.name == "resin":
        out.append(
            "Post-cure the resin parts fully (or seal them) so they do not inhibit the silicone's cure."
        )
    out += [
        "Coat every surface that touches elastomer with a thin film of mold release and let it dry.",
        "Mold A: stand tray_core on its base (cavity core up); lower tray_lid onto it, pins first, so "
        "the three keys enter their sockets and every pin enters its socket in the core's base.",
        f"Clamp mold A with four M3 x {bolt_len} mm screws and nuts through the corner holes.",
        "Push inlet_pin through the hole in the side of mold A until its head rests on the mold "
        "(a smooth rod of the same diameter, e.g. a drill shank, does the same job).",
        f"Mix {amounts['tray']['mix_g']:.1f} g of {mat} ({amounts['tray']['mix_ml']:.1f} mL), degas it, and "
        "pour it slowly in one thin stream into the pour spout until elastomer stands in every vent; "
        "tap the mold on the bench (or degas the filled mold, spout up) to free trapped air.",
        "Let it cure for the material's full demolding time, mold A standing as poured (lid up, level).",
        "Pull inlet_pin out along its axis; remove the screws; lift tray_lid off (its pins leave the "
        "pores); peel the tray off tray_core.",
        "Cut the spout and vent stubs flush with the tray's bottom face and the boss.",
        f"Mold B: stand top_plate pocket up, level. Mix {amounts['top-plate']['mix_g']:.1f} g "
        f"({amounts['top-plate']['mix_ml']:.1f} mL), degas, and fill the pocket exactly to its rim.",
        "Let the top plate cure fully in mold B (leave it in the mold).",
        f"Mix {amounts['bond']['mix_g']:.1f} g for the bond coat; brush a thin even coat (about "
        f"{prof.bond_layer_mm:g} mm) on the plate's free face and on the tray's "
        "wall tops.",
        "Lower the tray, open face down, over mold B's alignment pins (inlet on the side of the rib) "
        "until its walls rest on the plate; put a light flat weight on it.",
        "Let the bond cure fully, then pull the finished body off mold B.",
        "Check for leaks: close the inlet with the tube and press gently; the body should hold pressure.",
    ]
    return out
