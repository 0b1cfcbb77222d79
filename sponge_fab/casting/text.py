"""``casting.md``: the pours, the amounts to mix, the parts and the casting steps, for the bench."""

from __future__ import annotations

from sponge_fab.casting import plan
from sponge_fab.casting.checks import Check, summary
from sponge_fab.casting.model import MoldSet
from sponge_fab.design import Design


def casting_text(design: Design, molds: MoldSet, checks: list[Check]) -> str:
    """The casting sheet as Markdown."""
    prof = molds.profile
    lines = [
        f"# Casting {design.name}",
        "",
        f"Strategy `{molds.strategy}`, process `{prof.name}` ({prof.label}), elastomer "
        f"{design.material.name} (density {design.material.density_g_cm3:g} g/cm³).",
        "",
        "## Pours",
        "",
        "| pour | forms | body volume | mix (mL) | mix (g) |",
        "|---|---|---|---|---|",
    ]
    for pour in molds.pours:
        m = plan.mix(pour, design, prof)
        lines.append(
            f"| {pour.name} | {pour.region} | {pour.nominal_volume_mm3 / 1e3:.2f} cm³ | "
            f"{m['mix_ml']:.1f} | {m['mix_g']:.1f} |"
        )
    waste = plan.mix(molds.pours[0], design, prof)["waste_margin"]
    lines += [
        "",
        f"Amounts include the spout and vents and a {100 * waste:.0f} % waste margin (cup, stirrer, "
        "froth); no batch is smaller than the profile's minimum.",
        "",
        "## Parts (print flat as written, no supports)",
        "",
    ]
    for part in molds.parts:
        x, y, z = part.print_size_mm()
        lines.append(
            f"- `{design.name}_{part.name}` ({part.pour}): {part.description}; "
            f"{x:.0f} x {y:.0f} x {z:.0f} mm on the bed"
        )
    lines += ["", "## Steps", ""]
    lines += [f"{k}. {s}" for k, s in enumerate(plan.steps(design, molds), start=1)]
    lines += [
        "",
        "## Notes",
        "",
        f"- Draft: the cavity core's outer faces lean {prof.draft_deg:g}° (nominal size at mid-height, "
        "so the side walls are a little thicker at the bottom and thinner at the top, same volume); "
        f"pore pins and the core's holes lean {prof.pin_draft_deg:g}°, so every cylinder wall "
        "keeps the thickness h and the radius R the buckling prediction is for.",
        f"- Checks: {summary(checks)}." if checks else "- Checks were not run.",
        "",
    ]
    return "\n".join(lines)
