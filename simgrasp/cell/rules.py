"""The one outcome rule: when an object is damaged, when it is held, and how a grasp failed.

Used by the one grasp executor (:mod:`simgrasp.cell.executor`) behind the arm cell, the dataset
generator's floating hand and SGT, so that a dataset label and a benchmark trial mean exactly the same
thing.  Success as a person judges it (issue 31): the target's centre of mass has risen at least
:data:`SUCCESS_RISE` from where it lay before the grasp, it is still between both fingers (both touch it)
at the end of the hold, and it is not damaged.  A bowl lifted by its rim and hanging tilted from the
fingers is held; an object lying high on a pile, or balanced on one finger, is not.  The failures, in
:func:`grasp_class` (damage is judged first, by :func:`is_damaged`):

* ``drop``: it rose with the hand (its centre of mass at least SUCCESS_RISE up, at some check of the
  lift or hold), then left the fingers (not between both at the end);
* ``slip``: not a drop, and both fingers were on it at the end of closing: it was gripped but did not
  come up the 10 cm with the hand, or slid down in the fingers;
* ``miss``: neither: the fingers never closed on it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np

from simgrasp.objects.material import Material

#: Version of the grasp physics that decides outcomes, recorded in every run's identity (so a run made
#: on another physics is not resumed into a mixed folder, and tables can say which physics a run used).
#: 1: before issue 31 (flex at its block formula's stiffness, damage from the local jaw-axis strain,
#: success by the lowest point, the cell and the dataset verifier executing grasps separately).
#: 2: flex calibrated against each card (simgrasp/objects/flexcal.py), damage from ovalisation or a
#: yielding pinch, success by the centre of mass between both fingers, one executor for both carriers.
#: 3: the foam brick, the household sponge and the chips tube on flex forms of their own (in the
#: +-25 % band), the household cups' cards at the pads' height, a thin wall's flex skin on its scan
#: (skin radius half the wall), every deformable recalibrated: the flex changed for objects whose
#: specifications (and so a run's objects digest) did not.
PHYSICS_VERSION = 3

#: The target's centre of mass must end at least this much (m) above where it lay before the grasp.
SUCCESS_RISE = 0.10
#: Objects whose lowest point is this high above the table after a grasp are out of a clutter pile (m).
SUCCESS_HEIGHT = 0.10
#: VGN's success: a gap wider than this share of the hand's maximum opening (ethz-asl/vgn simulation.py
#: ``check_success``: ``gripper.read() > 0.1 * gripper.max_opening_width``, contacts on the hand).
VGN_MIN_OPENING = 0.1


#: A pinch counts when the local strain between the pads on one wall passes this: above what a
#: deformable's own weight gives at rest (under 5 %, tests/test_cell_deformable.py), so that pads
#: merely resting on a wall are no pinch.
PINCH_MIN = 0.05


def is_damaged(material: Material, max_ovalisation: float, max_indentation: float, peak_force: float) -> bool:
    """Plastic deformation of a thin-walled deformable, or fracture of a brittle object.

    The strains are :class:`simgrasp.cell.deform.StrainMonitor`'s:

    * ``max_ovalisation``: the largest change of the body's width through its centre along
      the jaw axis while the pads squeezed it across.  A thin ring yields in bending under that
      diametral load past the card's ``yield_strain`` (Roark table 9.2 case 1).
    * ``max_indentation``: the largest local strain while both pads were on one wall (a pinch).
      The wall is pressed through its thickness (40 N over a 17 x 17 mm pad: 0.14 MPa, 1/250 of
      PP's yield) and flattened under the pads; it yields only where flattening bends it past
      its yield strain (``pinch_yields``, :func:`simgrasp.objects.material.flattening_strain`:
      a 0.35 mm paper cup wall yes, a 1.7 mm PP wall of 065-i no).

    An elastomeric foam (``recovers``) springs back from any compression.  A rigid object
    without a ``crack_force`` cannot be damaged by the hand: the squeeze is at most the grasp
    force, and a force threshold is a damage criterion only where the material's failure is
    force-based (shell fracture).
    """
    if material.deformable and not material.recovers:
        if max_ovalisation > float(cast(float, material.yield_strain)):
            return True
        if material.pinch_yields and max_indentation > PINCH_MIN:
            return True
    return material.crack_force is not None and peak_force > float(material.crack_force)


def grasp_class(rise: float, max_rise: float, gripped_at_close: bool, between_fingers: bool) -> str:
    """``held``, ``drop``, ``slip`` or ``miss`` (the module doc): ``rise`` / ``max_rise``: how far the target's
    centre of mass is / was at most above where it lay (m); ``gripped_at_close``: both fingers on it at
    the end of closing; ``between_fingers``: both on it at the end of the hold."""
    if rise >= SUCCESS_RISE and between_fingers:
        return "held"
    if max_rise >= SUCCESS_RISE and not between_fingers:
        return "drop"
    return "slip" if gripped_at_close else "miss"


def tilt_deg(up_before: Sequence[float] | np.ndarray, up_after: Sequence[float] | np.ndarray) -> float:
    """The angle (degrees) between an object's up axis before and after (unit or not)."""
    a, b = np.asarray(up_before, float), np.asarray(up_after, float)
    c = float(a @ b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-12)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def vgn_success(touching: bool, width: float, max_width: float) -> bool:
    """VGN's success after the lift: the hand touches some object and its gap is wider than
    :data:`VGN_MIN_OPENING` of its maximum opening (closed on nothing, the gap would be shut)."""
    return bool(touching and width > VGN_MIN_OPENING * max_width)
