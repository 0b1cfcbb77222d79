"""Design stage: the validated, immutable design value and how it is read from YAML."""

from sponge_fab.design.load import design_from_dict, load_design
from sponge_fab.design.materials import Material, material_cards
from sponge_fab.design.model import Cell, Design, Inlet

__all__ = ["Cell", "Design", "Inlet", "Material", "design_from_dict", "load_design", "material_cards"]
