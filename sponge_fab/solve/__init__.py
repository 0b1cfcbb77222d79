"""Solve room: NGSolve shell buckling of the whole design under cavity pressure.

Public API for the build/report stage::

    result, run = analyse(design, fidelity="default", periodic=False)
    write_outputs(result, run, out_dir)   # fe_result.json, fe_modes.vtu, fe_mode1.png, ...
"""

from sponge_fab.solve.analyse import analyse
from sponge_fab.solve.output import write_outputs
from sponge_fab.solve.result import RATIO_FLAG, Convergence, FECell, FEMode, FEResult

__all__ = ["RATIO_FLAG", "Convergence", "FECell", "FEMode", "FEResult", "analyse", "write_outputs"]
