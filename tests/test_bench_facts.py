"""The record's facts (simgrasp.bench.facts): the width the executed jaws met, on known geometry.

A bowl's rim pinched between the pads met its wall, not the bowl: the old record's only width was the
whole extent across the line (160 mm here), so a rim grasp whose w_c was wider than the wall read as
"wider than the hand" (issue 32's ceiling_gap: 024_bowl, the cups and the mug).
"""

import numpy as np
import pytest

from simgrasp.bench.facts import enclosed_width, object_facts
from simgrasp.bench.failures import failure_class
from simgrasp.grasp.grasp import WorldGrasp


def box(x0: float, x1: float, y0: float = -0.03, y1: float = 0.03, z0: float = 0.0, z1: float = 0.06) -> np.ndarray:
    """The 8 corners of an axis-aligned box part (m)."""
    return np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], float)


#: Two walls 5 mm thick, 160 mm apart outside to outside: a bowl's (or a cup's) section across its rim.
BOWL = [box(-0.080, -0.075), box(0.075, 0.080)]


def grasp(x: float, w_o: float, w_c: float = 0.0) -> WorldGrasp:
    # TCP 3 cm below the walls' top: the fingertips reach well below it (they cut the walls)
    return WorldGrasp(np.array([x, 0.0, 0.03]), 0.0, w_o, w_c, 1.0)


def snap(parts: list[np.ndarray]) -> dict:
    return {"o": {"pos": [0.0, 0.0, 0.0], "quat": [1.0, 0.0, 0.0, 0.0], "parts": parts}}


def test_a_rim_pinch_met_the_wall_not_the_bowl():
    facts = object_facts(snap(BOWL), "o", grasp(-0.0775, 0.038))
    assert facts["object_width"] == pytest.approx(0.160, abs=1e-6)  # the extent across the line
    assert facts["enclosed_width"] == pytest.approx(0.005, abs=1e-6)  # what the pads met


def test_pads_that_land_on_both_walls_met_the_whole_bowl():
    # centred in the hollow with the pads 150 mm apart: both walls lie between them
    assert enclosed_width(BOWL, grasp(0.0, 0.155)) == pytest.approx(0.160, abs=1e-6)


def test_a_part_closer_than_a_finger_is_enclosed_with_the_one_between_the_pads():
    # a wall and a 10 mm gap, then another wall: no finger (22 mm with its margins) fits in the gap
    parts = [box(-0.010, 0.0), box(0.010, 0.020)]
    assert enclosed_width(parts, grasp(-0.005, 0.030)) == pytest.approx(0.030, abs=1e-6)


def test_nothing_between_the_pads_is_none():
    assert enclosed_width(BOWL, grasp(0.0, 0.040)) is None  # the pads open in the hollow


def test_the_rim_pinch_that_stops_short_of_the_wall_is_closing_too_wide_not_wider_than_the_hand():
    g = grasp(-0.0775, 0.038, 0.015)  # adaptive: w_c = 0.4 w_o, wider than the 5 mm wall
    r = {"success": False, "status": "slip", "grasp": g.to_dict(), "final_width": 0.015}
    r.update(object_facts(snap(BOWL), "o", g))
    assert failure_class(r) == "closing too wide"
