"""How pcr of the three published samples depends on the cylinder length: the linear solid of the
periodic 2 x 2 cell (coarse mesh, follower load, no mesh check) with the clear length between the
plates' inner faces at L, L + t/2 and L + t. L + t is the length the paper's shell FE gives its
cylinders: they run between the plates' mid-planes (the authors' public Abaqus decks, e.g. the
2 x 2 cell "W370" with 3 mm plates has its cylinder nodes from z = 0 to 40 mm). Writes
``validate/published_lengths.yaml`` and prints a Markdown table beside the measured pcr and the
paper's FE.

    python3 validate/published_lengths.py          # 9 runs, about 3 minutes
"""

from __future__ import annotations

import time

from _published import relative, row, samples, table, write

from sponge_fab.solve.analyse import analyse


def main() -> None:
    rows = []
    for sample, design in samples():
        for added in (0.0, design.t / 2, design.t):
            longer = design.replace(L=design.L + added)
            t0 = time.perf_counter()
            res, _ = analyse(longer, "coarse", periodic=True, model="solid", mesh_check="off")
            second = next((m for m in res.modes if m.n != res.modes[0].n), None)
            tail = {"other_n": [second.n, round(second.pcr_kpa, 4)] if second else None}
            rows.append(row(sample, res, t0, {"L_mm": longer.L, "added_mm": added}, tail))
    write(rows, "published_lengths.yaml")
    header = ["sample", "clear length (mm)", "pcr (kPa)", "vs measured", "vs paper FE", "n", "pattern"]
    header += ["lowest mode with another n (n, kPa)", "DOFs", "time"]
    table(
        header,
        (
            [
                r["sample"],
                f"{r['L_mm']:g} (L + {r['added_mm']:g})",
                f"{r['pcr_kpa']:.4f}",
                relative(r),
                relative(r, "paper_fe_kpa"),
                str(r["n"]),
                r["pattern"],
                f"{r['other_n'][0]}, {r['other_n'][1]:.4f}" if r["other_n"] else "-",
                f"{r['dofs']:,}",
                f"{r['seconds']:.0f} s",
            ]
            for r in rows
        ),
    )


if __name__ == "__main__":
    main()
