"""Material cards: data in ``sponge_fab/data/materials.yaml``, turned into small-strain constants."""

from __future__ import annotations

from functools import cache
from importlib import resources

import yaml
from pydantic import BaseModel, ConfigDict


class Material(BaseModel):
    """Small-strain elastic constants of the elastomer.

    ``E_mpa`` is Young's modulus in MPa, ``nu`` Poisson's ratio, ``density_g_cm3`` the
    density of the cured elastomer (1 g/cm^3 = 1e-9 t/mm^3).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    E_mpa: float
    nu: float
    density_g_cm3: float

    @property
    def shear_modulus_mpa(self) -> float:
        """Shear modulus mu = E / (2(1 + nu)) in MPa."""
        return self.E_mpa / (2.0 * (1.0 + self.nu))

    @property
    def bulk_modulus_mpa(self) -> float:
        """Bulk modulus K = E / (3(1 - 2 nu)) in MPa."""
        return self.E_mpa / (3.0 * (1.0 - 2.0 * self.nu))


def from_neo_hookean(name: str, c10_mpa: float, d1_per_mpa: float, density: float) -> Material:
    """Small-strain tangent of an Abaqus-style neo-Hookean card (mu = 2 C10, K = 2 / D1)."""
    mu = 2.0 * c10_mpa
    k = 2.0 / d1_per_mpa
    e = 9.0 * k * mu / (3.0 * k + mu)
    nu = (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu))
    return Material(name=name, E_mpa=e, nu=nu, density_g_cm3=density)


@cache
def material_cards() -> dict[str, Material]:
    """All named material cards shipped with the package, keyed by card name."""
    text = resources.files("sponge_fab").joinpath("data/materials.yaml").read_text()
    cards = {}
    for key, card in yaml.safe_load(text).items():
        if card["model"] == "neo-hookean":
            cards[key] = from_neo_hookean(key, card["C10_MPa"], card["D1_per_MPa"], card["density_g_cm3"])
        else:  # a linear card: E and nu given directly
            cards[key] = Material(
                name=key, E_mpa=card["E_MPa"], nu=card["nu"], density_g_cm3=card["density_g_cm3"]
            )
    return cards
