"""Build the bundled gripper from Python (the README's "Python API" example), without FE.

Run: python examples/build_gripper.py [OUT]
"""

from __future__ import annotations

import sys
from importlib import resources

import sponge_fab
from sponge_fab import BuildOptions


def main(out: str = "build/gripper4x2-api") -> sponge_fab.BuildResult:
    design = sponge_fab.load_design(resources.files("sponge_fab") / "templates" / "gripper4x2.yaml")
    thin = design.replace(h={"rows": [1.4, 2.5]})  # a variant: thinner first row
    for cell in sponge_fab.predict(thin)[:: thin.cols]:
        print(f"row {cell.row}: h = {cell.h_mm} mm, pcr = {cell.pcr_kpa:.3f} kPa, n = {cell.buckling.n}")
    result = sponge_fab.build(thin, out, BuildOptions(fe=False))
    print(f"wrote {len(result.files)} files into {result.out}; report: {result.report_path}")
    return result


if __name__ == "__main__":
    main(*sys.argv[1:2])
