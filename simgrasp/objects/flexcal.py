"""The measured calibration of each deformable's flex against its material card.

A deformable's flex (:mod:`simgrasp.objects.mjcf`) gets its Young's modulus from
a block formula (:func:`simgrasp.objects.mjcf.flex_young`), which the pads do
not meet exactly: a 2 x 2 x 3 trilinear grid with its base pinned, a tube's
hollow, the contact in series.  The force a squeeze needs is linear in E, so
one factor per object, measured, brings the stiffness the pads meet to the
card's: ``python experiments/physics/calibrate.py`` squeezes every deformable
of ycb50 and household50 with the hand's pads (:mod:`simgrasp.datagen.calibration`)
and writes :data:`CALIBRATION` (the factor, the card it was measured against
and the fit), which the flex build reads here.

An object not in the file (a procedural or imported one) keeps factor 1: its
flex is uncalibrated.  An object whose card changed since it was measured is
an error, not a silently wrong flex: the file names the card's stiffness.
An object's ``meta["flex_young_factor"]`` overrides the file (the calibration's
own trials).

The file also holds each object's flex form (:class:`FlexForm`: the trilinear grid's
cells and which nodes are pinned to the body) where it is not :data:`DEFAULT_FORM`:
on a low foam block the pinned base's height dependence is more than one factor can
undo, so those get a grid whose pinned nodes lie away from the pads
(``experiments/physics/calibrate.py``, ``FORMS``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from simgrasp import ASSETS
from simgrasp.objects.spec import ObjectSpec

CALIBRATION = ASSETS / "objects" / "flex_calibration.json"
#: meta key of a per-object override of the factor (the calibration's trials set it).
OVERRIDE = "flex_young_factor"
#: meta key of a per-object override of the flex form (the calibration's trials set it).
OVERRIDE_FORM = "flex_form"
#: How the pinned nodes are chosen: "base", every node of the base layer; "base_ends", the base
#: layer's first and last rows along the block's long side (the rows under a squeeze across the
#: narrow side stay free, as a body resting on the table is).
PIN_LAYOUTS = ("base", "base_ends")


@dataclass(frozen=True)
class FlexForm:
    """A deformable's flex: trilinear cells (x, y, z) over its box and the layout of its pinned nodes."""

    cells: tuple[int, int, int]
    pins: str = "base"

    def __post_init__(self) -> None:
        if len(self.cells) != 3 or min(self.cells) < 1:
            raise ValueError(f"flex cells must be 3 positive counts, got {self.cells}")
        if self.pins not in PIN_LAYOUTS:
            raise ValueError(f"flex pins must be one of {PIN_LAYOUTS}, got {self.pins!r}")

    def to_dict(self) -> dict[str, Any]:
        return {"cells": list(self.cells), "pins": self.pins}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FlexForm:
        cells = [int(c) for c in d["cells"]]
        if len(cells) != 3:
            raise ValueError(f"flex cells must be 3 positive counts, got {cells}")
        return cls((cells[0], cells[1], cells[2]), str(d.get("pins", "base")))


#: The flex of every deformable without a form of its own: one cell across, two up, so the
#: mid-height nodes deform as freely as the top while the base nodes are pinned to the body
#: (MuJoCo requires a flex inside a moving body to be pinned to it).
DEFAULT_FORM = FlexForm((1, 1, 2), "base")
#: A card's stiffness is the calibrated one when within this relative difference (rounding of the stored card).
CARD_TOL = 1e-3


@lru_cache(maxsize=1)
def entries() -> dict[str, dict[str, Any]]:
    """The committed calibration, by object name ({} when the file does not exist)."""
    if not CALIBRATION.exists():
        return {}
    return dict(json.loads(CALIBRATION.read_text())["objects"])


def young_factor(obj: ObjectSpec) -> float:
    """The measured factor on the flex's block-formula Young's modulus for ``obj`` (module doc)."""
    if OVERRIDE in obj.meta:
        return float(obj.meta[OVERRIDE])
    e = entries().get(obj.name)
    if e is None:
        return 1.0
    k = float(obj.material.stiffness or 0.0)
    if abs(k - float(e["card_stiffness"])) > CARD_TOL * max(k, 1e-9):
        raise ValueError(
            f"{obj.name}: its card's stiffness {k:g} N/m is not the {e['card_stiffness']:g} N/m its flex was "
            f"calibrated against ({CALIBRATION.name}); rerun python experiments/physics/calibrate.py"
        )
    return float(e["young_factor"])


def flex_form(obj: ObjectSpec) -> FlexForm:
    """The flex form of ``obj`` (module doc): its override, its calibration entry's, else :data:`DEFAULT_FORM`."""
    if OVERRIDE_FORM in obj.meta:
        return FlexForm.from_dict(obj.meta[OVERRIDE_FORM])
    e = entries().get(obj.name)
    if e is None or "flex_form" not in e:
        return DEFAULT_FORM
    return FlexForm.from_dict(e["flex_form"])
