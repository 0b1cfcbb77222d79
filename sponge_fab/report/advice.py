"""Warnings in plain language: what happened, why it matters for the print, what to do.

The stages phrase their warnings for engineers; :func:`advise` recognises each kind and adds the
reader's version. The stage's own sentence is kept as the technical detail. A warning of a kind
not listed here is still shown, with its sentence as the headline and advice to read it.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Advice:
    """One warning for the reader. ``level`` is ``warning`` (act before printing) or ``note``
    (for information); ``detail`` is the stage's technical sentence."""

    title: str
    why: str
    todo: str
    detail: str
    level: str = "warning"


Rule = tuple[re.Pattern, Callable[[re.Match, str], Advice]]


def _near_modes(m: re.Match, text: str) -> Advice:
    return Advice(
        f"{m['k']} buckling shapes lie within 2 % of the lowest pressure",
        "The cells buckle at almost the same pressure, so in the printed part small differences "
        "(a wall a little thinner, a bubble) decide which cells collapse first and in which "
        "pattern. The pattern shown here is only one of several equally likely ones.",
        "If the part must buckle in a set order, make the wall thicknesses of the groups differ "
        "more; otherwise expect the first cells to buckle to vary from print to print.",
        text,
    )


def _near_modes_one_group(m: re.Match, text: str) -> Advice:
    return Advice(
        f"For information: the cells with h = {m['h']} mm buckle together, as designed",
        f"{m['k']} buckling shapes lie within 2 % of the lowest pressure, and all of them move "
        "only cells of one wall thickness: the group buckles at one pressure, which is what it is "
        "designed for. Which of its cells go first, and the pattern they make, are chosen by small "
        "differences in the printed part.",
        "Nothing to change for a group that is to act together; expect the order within the group "
        "to vary from print to print.",
        text,
        level="note",
    )


def _lobes(m: re.Match, text: str) -> Advice:
    return Advice(
        "For information: lowest pressure for each number of lobes",
        "The FE found buckling shapes with different numbers of lobes (the bumps around a "
        "cylinder) at nearby pressures. The lowest one is what the part should show.",
        "Nothing to do before printing. When you test the part, count the lobes and compare.",
        text,
        level="note",
    )


def _collective(m: re.Match, text: str) -> Advice:
    return Advice(
        f"For information: most cells buckle together at {m['p']} kPa",
        "Above this pressure the whole array collapses, not just the weakest cells.",
        "Keep the working pressure below it if only some cells should buckle.",
        text,
        level="note",
    )


def _fe_vs_formula(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cell ({m['cell']}): the finite-element check and the formula disagree",
        f"The formula predicts {m['ana']} kPa, the FE {m['fe']} kPa. The actuation windows above "
        "are planned with the formula, so their pressures may be off for this cell.",
        "Plan the pressures with the FE value; if it matters, test-inflate a print of this cell.",
        text,
    )


def _fe_lobes(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cells {m['cells']}: the FE predicts {m['fe']} lobes where the formula predicts {m['ana']}",
        "The pores of these cells will buckle into a different shape than the simple formula says: "
        f"{m['fe']} bumps around each pore instead of {m['ana']}. That changes how a buckled pore "
        "closes on an object or a tube.",
        "Expect the FE lobe count. If the shape matters, change h (or L) of these cells and run "
        "the build again; count the lobes on the first cast part.",
        text,
    )


def _fe_ratio(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cells {m['cells']}: the FE buckling pressure is {m['span']} % from the formula's",
        "The actuation windows above are planned with the formula, so their pressures are off for "
        "these cells by about that much.",
        "Plan the pressures with the FE values (sponge-fab design --check-fe rescales the walls "
        "for you), or change h of these cells.",
        text,
    )


def _fe_unreached(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cell ({m['cell']}): no FE buckling pressure",
        "The finite-element check found no buckling shape that moves this cell, so its pressure "
        "comes from the formula alone and is unchecked.",
        "Validate again at another fidelity or with a higher --max-pcr-kpa before you rely on it.",
        text,
    )


def _narrow_window(m: re.Match, text: str) -> Advice:
    kind = "grasp" if m["grasp"] else "buckle"
    return Advice(
        f"Groups {m['a']} and {m['b']} may {kind} together",
        "The pressure range in which one group is active and the next is not is narrower than the "
        "uncertainty of the model, so in the printed part both groups may respond at once.",
        "Make the wall-thickness difference between the two groups larger, or treat them as "
        "one group when you drive the part.",
        text,
    )


def _grasp_low(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cell ({m['cell']}): the measured grasp pressure is below its buckling pressure",
        "A cell cannot grasp before it buckles, so the measurement and the prediction do not fit.",
        "Check the measured value in the design file (units are kPa).",
        text,
    )


def _thin_walls(m: re.Match, text: str) -> Advice:
    return Advice(
        f"{m['k']} cell walls are thinner than the mold process can cast",
        f"The {m['process']} process needs walls of at least {m['min']} mm; thinner walls may not "
        "fill with elastomer or may tear on demolding.",
        "Make those walls thicker, or choose a finer process profile (e.g. resin molds).",
        text,
    )


def _thick_shell(m: re.Match, text: str) -> Advice:
    return Advice(
        "The walls are thick for the simple buckling formula",
        f"With h/R = {m['hr']} the thin-shell formula is less accurate.",
        "Run the FE check (do not pass --no-fe) and plan the pressures with its values.",
        text,
    )


def _mold_check(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Mold check '{m['check']}' needs a look ({m['subject']})",
        "The molds were built, but this check is close to its limit: the part may print or "
        "demold less cleanly than planned.",
        "Read the detail; check that part in your slicer before printing.",
        text,
    )


def _nl_no_pcr(m: re.Match, text: str) -> Advice:
    return Advice(
        "The nonlinear inflation ended before the pores buckled",
        f"The build follows the inflation to a fixed volume. At its end, {m['p']} kPa, the pores "
        f"had not buckled yet (the formula says {m['ana']} kPa): the body stiffens as it inflates, "
        "so the nonlinear check gives no buckling pressure. The buckling pressures elsewhere in "
        "this report come from the formula and, where it ran, the linear FE.",
        "Run sponge-fab inflate on the design with a larger --to-volume (or --to-pressure) to "
        "follow the path through buckling before you rely on its numbers.",
        text,
    )


def _nl_no_contact(m: re.Match, text: str) -> Advice:
    return Advice(
        f"Cells {m['cells']}: no predicted grasp pressure",
        "On the computed inflation these pores never close down to the object diameter given in "
        "the design, so no contact pressure could be predicted for them.",
        "Check actuation.object_diameter (mm), follow the path further with sponge-fab inflate "
        "--to-volume, or give measured grasp pressures (actuation.grasp).",
        text,
    )


def _nl_windows_kept(m: re.Match, text: str) -> Advice:
    return Advice(
        "The grasp windows were not re-planned from the predicted contact pressures",
        "Some cells have neither a measured grasp pressure nor a predicted one, so the windows "
        "above are still planned from the design's own data.",
        "Give an object diameter or a measured grasp pressure for every cell that must grasp.",
        text,
    )


def _nl_predicted_windows(m: re.Match, text: str) -> Advice:
    return Advice(
        "For information: the grasp windows use predicted contact pressures",
        "Where the design gives no measured grasp pressure, the windows use the pressure at which "
        "the nonlinear inflation closes each pore onto its object. That is the onset of contact, "
        "not the pressure at which the part holds the object firmly.",
        "Plan a little above these pressures and measure the grasp on the first cast part.",
        text,
        level="note",
    )


def _nl_snap(m: re.Match, text: str) -> Advice:
    return Advice(
        f"For information: the body snaps at {float(m['dv']) / 1000:.2f} ml",
        "Past the buckling pressure the computed path turns back in volume. A body filled by a "
        "syringe or pump, which sets the volume, jumps there: its pressure drops at once from "
        f"{float(m['p0']):.3f} to {float(m['p1']):.3f} kPa while the pores change shape. The curve "
        "draws this jump as a vertical line; the grey part of the path is never reached in such an "
        "experiment.",
        "Expect a sudden change of shape, with a click, at this volume. If you inflate by "
        "pressure instead (a regulator), the body jumps at the buckling pressure to a larger volume.",
        text,
        level="note",
    )


def _nl_failed_jump(m: re.Match, text: str) -> Advice:
    return Advice(
        f"The snap at {float(m['dv']) / 1000:.2f} ml could not be computed directly",
        "Past the buckling pressure the computed path turned back in volume, and the search for the "
        "shape the body snaps to, at that volume, did not find it. The path went on along the "
        "unstable shapes instead: where it comes back past that volume the snap is read off the "
        "path; otherwise the path stops there.",
        f"Trust the curve up to {float(m['p']):.3f} kPa; beyond it, check the report's other notes on "
        "this snap, and measure the first cast part.",
        text,
        level="note",
    )


def _nl_open_snap(m: re.Match, text: str) -> Advice:
    return Advice(
        "The nonlinear inflation ended in the middle of a snap",
        "The computed path turned back in volume after buckling and ended before it came back, so "
        "the shape the body jumps to was not computed. The pattern and the pore widths shown are "
        "those of an unstable state.",
        "Run sponge-fab inflate on the design with a larger --to-volume to follow the path past the snap.",
        text,
    )


def _nl_pattern_early(m: re.Match, text: str) -> Advice:
    return Advice(
        "For information: the buckling pattern was read just after buckling",
        "The inflation ended before 1.2 x the volume at buckling, where the pattern is normally "
        "read, so the pattern shown is the one at the last state the experiment reaches (the "
        "path's last state on the volume-controlled path).",
        "Follow the path further with sponge-fab inflate --to-volume if the pattern matters.",
        text,
        level="note",
    )


RULES: tuple[Rule, ...] = (
    (
        re.compile(
            r"^nonlinear: no pcr read: the path ends before buckling, at p = (?P<p>[\d.]+) kPa "
            r"\(analytical pcr (?P<ana>[\d.]+) kPa\)"
        ),
        _nl_no_pcr,
    ),
    (re.compile(r"^nonlinear: the pores of cells (?P<cells>.+?) do not reach their objects"), _nl_no_contact),
    (re.compile(r"^nonlinear: the grasp windows keep their data"), _nl_windows_kept),
    (re.compile(r"^grasp windows use predicted contact onsets"), _nl_predicted_windows),
    (re.compile(r"^nonlinear: pattern read at the last state"), _nl_pattern_early),
    (
        re.compile(
            r"^nonlinear: snap-back at dV = (?P<dv>[\d.]+) mm\^3: the volume turns back after "
            r"(?P<p0>[\d.]+) kPa(?: and the path returns to that volume at|; the jump at fixed "
            r"volume was computed .*? lands at) (?P<p1>[\d.]+) kPa"
        ),
        _nl_snap,
    ),
    (
        re.compile(
            r"^nonlinear: the jump at fixed volume after dV = (?P<dv>[\d.]+) mm\^3 \((?P<p>[\d.]+) "
            r"kPa\) failed"
        ),
        _nl_failed_jump,
    ),
    (re.compile(r"^nonlinear: the path ends on a branch that is unstable"), _nl_open_snap),
    (
        re.compile(r"^(?P<k>\d+) modes lie within 2 % .*? of one wall thickness \(h = (?P<h>[\d.]+) mm\)"),
        _near_modes_one_group,
    ),
    (re.compile(r"^(?P<k>\d+) modes lie within 2 %"), _near_modes),
    (re.compile(r"^lowest mode per lobe count"), _lobes),
    (re.compile(r"^first collective mode .*?: (?P<p>[\d.]+) kPa"), _collective),
    (
        re.compile(
            r"^cell \((?P<cell>\d+,\d+)\): FE and analytical pcr differ.*?FE (?P<fe>[\d.]+) kPa vs "
            r"(?P<ana>[\d.]+) kPa"
        ),
        _fe_vs_formula,
    ),
    (
        re.compile(
            r"^cells (?P<cells>.+?): FE buckles them with n = (?P<fe>\d+) lobes, the analytical model "
            r"predicts n = (?P<ana>\d+)"
        ),
        _fe_lobes,
    ),
    (
        re.compile(r"^cells (?P<cells>.+?): the FE buckling pressure is (?P<span>[+-]\d+( to [+-]\d+)?) %"),
        _fe_ratio,
    ),
    (re.compile(r"^cell \((?P<cell>\d+,\d+)\): no FE buckling pressure"), _fe_unreached),
    (re.compile(r"^(?P<grasp>grasp )?window (?P<a>\d+)-(?P<b>\d+) is too narrow"), _narrow_window),
    (re.compile(r"^actuation\.grasp of cell \((?P<cell>\d+,\d+)\)"), _grasp_low),
    (
        re.compile(
            r"^(?P<k>\d+) cell walls are thinner than the (?P<process>\S+) process's minimum of "
            r"(?P<min>[\d.]+) mm"
        ),
        _thin_walls,
    ),
    (re.compile(r"^h/R = (?P<hr>[\d.]+) exceeds"), _thick_shell),
    (re.compile(r"^mold check (?P<check>\S+) \((?P<subject>[^)]*)\)"), _mold_check),
)


def advise(text: str) -> Advice:
    """The reader's version of one stage warning (see the module docstring)."""
    for pattern, make in RULES:
        m = pattern.search(text)
        if m:
            return make(m, text)
    head = text.split(":")[0].strip()
    return Advice(
        head[:1].upper() + head[1:],
        "The build flagged this; it may affect the print.",
        "Read the technical detail below before printing.",
        text,
    )
