"""sponge-fab: design, fabricate and validate inflatable soft porous metamaterials (SPoNGe).

The pipeline is one-way: design -> geometry -> molds -> mesh -> solve -> report.
Internal units everywhere: mm, N, MPa (= N/mm^2); pressures are shown to users in kPa.
"""

from sponge_fab.design import Design, load_design

__version__ = "0.1.0"
__all__ = ["Design", "load_design", "__version__"]
