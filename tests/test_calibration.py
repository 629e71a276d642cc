"""Calibrated deformables: cards from what the pads touch, and a flex that meets its card.

The committed calibration (``assets/objects/flex_calibration.json``, made by
``python experiments/physics/calibrate.py``) is checked against the band and the current
cards here (fast); a slow test squeezes one cup again in the physics.
"""

import copy
import importlib.util
import re

import numpy as np
import pytest
from conftest import EXPERIMENTS

from simgrasp.datagen import calibration as cal
from simgrasp.embodiments import default_hand
from simgrasp.hand import MIN_TCP_HEIGHT
from simgrasp.objects import flexcal
from simgrasp.objects.geometry import narrowest_xy, squeeze_width
from simgrasp.objects.household import load_household50
from simgrasp.objects.library import load_object_set
from simgrasp.objects.mjcf import object_vertices


def _calibrate_script():
    spec = importlib.util.spec_from_file_location("calibrate", EXPERIMENTS / "physics" / "calibrate.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


CALIBRATE = _calibrate_script()


def _deformables():
    return [o for o in load_object_set("ycb50") + load_household50() if o.material.deformable]


def _doc():
    import json

    return json.loads(flexcal.CALIBRATION.read_text())


def test_every_deformable_has_a_calibration_measured_against_its_current_card():
    objs = {o.name: o for o in _deformables()}
    entries = _doc()["objects"]
    assert set(entries) == set(objs)
    for name, o in objs.items():
        e = entries[name]
        assert e["card_stiffness"] == o.material.stiffness, name
        assert e["card_yield_strain"] == o.material.yield_strain, name
        assert flexcal.young_factor(o) == e["young_factor"] > 0, name
        # 4 yaws at each height (2, or 1 on a body lower than a pad above the lowest TCP: 026_sponge)
        depths = cal.depths_for(o, MIN_TCP_HEIGHT, default_hand().pad_height)
        assert len(e["tests"]) == cal.N_YAWS * len(depths), name
        assert sorted({t["depth"] for t in e["tests"]}) == pytest.approx(sorted(depths), abs=1e-6), name
        assert len(depths) == 2 or name == "026_sponge", name


def test_a_body_fitted_at_one_yaw_is_also_measured_beyond_it_and_meets_its_card_there():
    """026_sponge: the default hand opens around it at one yaw and one bench height, so its fit repeats one test;
    calibrate.py squeezes it again over the yaws the widest hand shipped can open around it, at that height and
    at the lowest TCP (where its grasps are executed), and each stays in the band."""
    entries = _doc()["objects"]
    one_yaw = {n for n, e in entries.items() if len({round(t["yaw_deg"], 6) for t in e["tests"]}) == 1}
    assert one_yaw == {n for n, e in entries.items() if "beyond_one_yaw" in e} == {"026_sponge"}
    for name in one_yaw:
        e = entries[name]
        tests = e["beyond_one_yaw"]
        assert len({round(t["yaw_deg"], 6) for t in tests}) == cal.N_YAWS, name
        assert len({round(t["depth"], 6) for t in tests}) == 2, name
        for t in tests:
            assert t["stiffness"] == pytest.approx(e["card_stiffness"], rel=CALIBRATE.BAND), (name, t)


def test_every_deformable_meets_its_card_within_the_band_at_every_yaw_and_height():
    entries = _doc()["objects"]
    out = {name for name, e in entries.items() if not CALIBRATE.in_band(e)}
    # those the lumped flex cannot bring into the band, each with its measured reason (calibration.md)
    assert out == set(cal.OUT_OF_BAND), sorted(out)


def test_the_committed_report_is_the_one_the_calibration_file_makes():
    assert (EXPERIMENTS / "physics" / "calibration.md").read_text() == CALIBRATE.report(_doc())


def test_a_card_changed_since_calibration_is_an_error_not_a_silently_wrong_flex():
    cup = next(o for o in load_object_set("ycb50") if o.name == "065-a_cups")
    stale = copy.deepcopy(cup)
    object.__setattr__(stale, "material", type(cup.material)(**{**cup.material.to_dict(), "stiffness": 999.0}))
    with pytest.raises(ValueError, match="rerun python experiments/physics/calibrate.py"):
        flexcal.young_factor(stale)
    stale.meta[flexcal.OVERRIDE] = 2.5  # the calibration's own trials
    assert flexcal.young_factor(stale) == 2.5


def _number(source: str, pattern: str) -> float:
    m = re.search(pattern, source)
    assert m, (pattern, source)
    return float(m.group(1))


def test_each_scan_card_is_taken_from_its_stored_shape():
    """Cups: the body's radius under the pads (not the rim's flange) and a wall from mass and density;
    foam: across its narrowest side, the stored pose squared up so its box is its own."""
    for o in (o for o in load_object_set("ycb50") if o.material.deformable):
        v = object_vertices(o)
        ext = v.max(axis=0) - v.min(axis=0)
        src = o.material.source
        width, normal, across = narrowest_xy(v)
        # squared up: the narrowest side along x, so the axis-aligned box is the object's own
        assert ext[0] == pytest.approx(width, abs=1e-3) and ext[1] == pytest.approx(across, abs=1e-3), o.name
        if o.material.recovers:
            assert _number(src, r"W (\d+) mm") == pytest.approx(ext[0] * 1e3, abs=1.0), o.name
            assert _number(src, r"A = (\d+) x") == pytest.approx(ext[1] * 1e3, abs=1.0), o.name
        else:
            r_out = _number(src, r"body outer radius ([\d.]+) mm")
            assert r_out == pytest.approx(squeeze_width(o) * 500, abs=0.1), o.name
            assert r_out < ext[0] * 500 - 2.0, o.name  # the body, narrower than the rim's flange
            wall = _number(src, r"= ([\d.]+) mm; mean radius")
            assert 1.2 <= wall <= 1.8, o.name  # PP stacking cups: 1.3-1.5 mm from their masses


def test_the_foam_brick_card_is_its_real_50_mm_side():
    brick = next(o for o in load_object_set("ycb50") if o.name == "061_foam_brick")
    ext = np.ptp(object_vertices(brick), axis=0)
    assert sorted(np.round(ext * 1e3)) == pytest.approx([51, 52, 77], abs=1.5)
    assert "W 52 mm" in brick.material.source


@pytest.mark.sim
@pytest.mark.slow
def test_the_pads_meet_the_cards_stiffness_on_a_cup_squeezed_again():
    """065-a squeezed again in the physics (2 yaws, 1 height) with its committed factor: within the band."""
    cup = next(o for o in load_object_set("ycb50") if o.name == "065-a_cups")
    hand = default_hand()
    f_y = cal.card_yield_force(cup)
    ks = [cal.squeeze(cup, yaw, cal.DEPTHS[0], CALIBRATE.YIELD_MARGIN * f_y).stiffness for yaw in (0.0, np.pi / 4)]
    for k in ks:
        assert k == pytest.approx(cup.material.stiffness, rel=CALIBRATE.BAND), ks
    assert hand.max_width > squeeze_width(cup)
