"""How far to trust an analytical pcr: the model's error against the published measurements.

The margin is computed, not typed in: each published 4 x 4 sample of ``sponge_fab/data/published.yaml``
(geometry and measured pcr) is predicted with the chosen shell theory, and the margin is the largest
relative error ``|pcr_model / pcr_measured - 1|`` over the samples. A predicted pcr is then read as
the band ``pcr * (1 - margin) .. pcr * (1 + margin)``.

The band is symmetric on purpose: both theories over-predicted most samples, but three samples
that share one wall (h = 1.5 mm) cannot pin down a bias for other walls and lengths, so the
largest error is used on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import resources

import yaml

from sponge_fab.analytical import predict
from sponge_fab.design import design_from_dict
from sponge_fab.errors import StageError

# Package data (read with importlib.resources, so a wheel install has it); validate/published.yaml
# in the repository is a link to this file.
PUBLISHED = "data/published.yaml"


@dataclass(frozen=True)
class Margin:
    """Relative half-width ``rel`` of the band around a predicted pressure, and its evidence.

    ``errors`` holds (sample id, signed error pcr_model / pcr_measured - 1) per published sample.
    """

    model: str
    rel: float
    errors: tuple[tuple[str, float], ...]

    @property
    def source(self) -> str:
        """One line naming where the margin comes from."""
        errs = ", ".join(f"{sid} {100 * e:+.1f} %" for sid, e in self.errors)
        return (
            f"largest error of the {self.model} model against the published measured pcr "
            f"({errs}; sponge_fab/{PUBLISHED})"
        )

    def as_dict(self) -> dict:
        return {
            "model": self.model,
            "rel": round(self.rel, 6),
            "source": self.source,
            "errors": {sid: round(e, 6) for sid, e in self.errors},
        }


@cache
def model_margin(model: str) -> Margin:
    """The margin of the analytical ``model`` ("donnell" or "sanders") from the published samples."""
    try:
        published = yaml.safe_load((resources.files("sponge_fab") / PUBLISHED).read_text())
    except OSError as exc:
        raise StageError(
            f"sponge_fab/{PUBLISHED}: cannot read the published reference values ({exc.strerror})"
        ) from None
    errors = []
    for s in published["samples"]:
        design = design_from_dict(
            {
                "name": s["id"],
                "rows": 1,
                "cols": 1,
                "R": s["R"],
                "L": s["L"],
                "h": s["h"],
                "d": s["d"],
                "t": s["t"],
                "a": s["a"],
                "model": model,
                "material": "elite-double-8",  # the card built from the published C10, D1 (tested)
            },
            source=f"sponge_fab/{PUBLISHED}",
        )
        pcr = predict(design)[0].pcr_kpa
        errors.append((s["id"], pcr / s["pcr_experiment"] - 1.0))
    return Margin(model, max(abs(e) for _, e in errors), tuple(errors))
