"""Deformable objects: a flex that settles, strain that follows the closing width, damage past yield,
the same outcome from the arm cell and the dataset generator's floating hand."""

import numpy as np
import pytest

import simgrasp  # noqa: F401
from simgrasp.cell import rules
from simgrasp.datagen.rig import PlacedObject, Rig
from simgrasp.datagen.verify import VerifyConfig, verify_grasp
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.household import load_household50
from simgrasp.objects.material import DEFORMABLE, Material
from simgrasp.objects.spec import ObjectSpec, Part
from simgrasp.simulation import Cell

#: A 5 cm soft block (foam-like: 600 N/m, yield at 25 % strain) standing on the table.
SOFT = Material(DEFORMABLE, "test foam", stiffness=600.0, yield_strain=0.25, source="test values")
X, Y = 0.5, 0.0


def soft_block(name="soft") -> ObjectSpec:
    return ObjectSpec(
        name, [Part("box", size=(0.025, 0.025, 0.03), pos=(0, 0, 0.03))], mass=0.05, friction=0.8, material=SOFT
    )


@pytest.fixture(scope="module")
def cell():
    c = Cell([soft_block()])
    yield c
    c.close()


def _grasp(cell, yaw, wc, wo=0.075):
    cell.reset()
    cell.set_object_pose("soft", (X, Y, cell.resting_height("soft") + 0.001))
    assert cell.settle(1.5)
    return cell.execute(WorldGrasp(np.array([X, Y, 0.03]), yaw, wo, wc), "soft")


@pytest.mark.sim
def test_a_flex_object_settles_without_blowing_up():
    objs = {o.name: o for o in load_household50()}
    for name in ("paper_cup", "sponge", "chips_can"):
        c = Cell([objs[name]])
        try:
            c.set_object_pose(name, (X, Y, c.resting_height(name) + 0.002))
            assert c.settle(2.0), name
            point, axis = np.array([X, Y, 0.03]), np.array([1.0, 0.0, 0.0])
            # rests close to its own shape (the 58 N/m paper cup sags under its 12 g: ~3 % bulge)
            assert abs(c.strains.strain(c.data, 0, point, axis)) < 0.05, name
            assert np.all(np.isfinite(c.data.qpos))
        finally:
            c.close()


@pytest.mark.sim
@pytest.mark.slow
def test_strain_grows_as_the_closing_width_shrinks_and_damage_starts_past_yield(cell):
    strains, ovals, damage = [], [], []
    for wc in (0.045, 0.040, 0.032, 0.024):
        out = _grasp(cell, 0.0, wc)
        strains.append(out.max_strain)
        ovals.append(out.max_ovalisation)
        damage.append(out.damage)
        assert not out.sim_error, out.to_dict()
    assert all(b > a for a, b in zip(strains, strains[1:])), strains
    # 50 mm block: the gap alone gives 10 % at w_c 45 mm and 52 % at 24 mm; the flex reads
    # more (17 % and more: the nodes move past the pads' faces, a known weakness of the lumped flex)
    assert 0.1 <= strains[0] < 0.25 and strains[-1] > 0.5
    # damage is judged on the body's ovalisation (the pads straddle the block's centre throughout)
    assert all(b > a for a, b in zip(ovals, ovals[1:])), ovals
    assert damage == [s > SOFT.yield_strain for s in ovals] and damage[0] is False and damage[-1] is True


@pytest.mark.sim
@pytest.mark.slow
def test_a_soft_block_deforms_the_same_whatever_the_jaw_direction(cell):
    a = _grasp(cell, 0.0, 0.035).max_strain
    b = _grasp(cell, np.pi / 4, 0.035).max_strain  # across the diagonal the block is 71 mm wide
    c = _grasp(cell, np.pi / 2, 0.035).max_strain
    assert a == pytest.approx(c, rel=0.1)
    # along the diagonal the square block is sqrt(2) x 50 mm wide: a larger strain, of the same kind
    assert b > a


@pytest.mark.sim
@pytest.mark.slow
def test_damage_appears_below_a_mu_threshold_on_the_paper_cup():
    cup = next(o for o in load_household50() if o.name == "paper_cup")
    from simgrasp.trial import run_trial

    c = Cell([cup])
    try:
        lo = run_trial(cup, seed=0, mu=0.1, cell=c).outcome
        hi = run_trial(cup, seed=0, mu=0.9, cell=c).outcome
    finally:
        c.close()
    # closed to 10 % of its opening the paper cup yields: its body ovalised past yield, or (since physics 3
    # puts the flex skin on the scan's faces, the grasp lands on a wall) a pinch creased the wall
    crushed = lo.max_ovalisation > cup.material.yield_strain
    creased = cup.material.pinch_yields and lo.max_indentation > rules.PINCH_MIN
    assert lo.damage and (crushed or creased), lo.to_dict()
    assert not hi.damage, hi.to_dict()
    assert hi.max_ovalisation <= lo.max_ovalisation and hi.max_indentation < lo.max_indentation, hi.to_dict()


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize(
    "spec",
    [soft_block(), ObjectSpec("hard", [Part("box", size=(0.025, 0.025, 0.03), pos=(0, 0, 0.03))], mass=0.05)],
    ids=["deformable", "rigid"],
)
def test_arm_and_floating_hand_agree_on_the_same_grasp(spec):
    name = spec.name
    for wc, expect in ((0.045, "success"), (0.015, "damage" if spec.material.deformable else "success")):
        cell = Cell([spec])
        try:
            cell.set_object_pose(name, (X, Y, cell.resting_height(name) + 0.001))
            assert cell.settle(1.5)
            arm = cell.execute(WorldGrasp(np.array([X, Y, 0.03]), 0.0, 0.075, wc), name)
        finally:
            cell.close()
        rig = Rig([PlacedObject(name, spec, np.array([X, Y, 0.001]))])
        rig.settle(1.0)
        hand = verify_grasp(
            rig, rig.get_state(), name, WorldGrasp(np.array([X, Y, 0.03]), 0.0, 0.075, wc), VerifyConfig()
        )
        assert arm.status == hand.status == expect, (wc, arm.to_dict(), hand)
        if spec.material.deformable:
            assert hand.max_strain == pytest.approx(arm.max_strain, abs=0.05)


def _textured_soft_box(name: str, textured: bool) -> ObjectSpec:
    """A 5 cm soft box with a visual mesh; the texture (red) differs from its rgba (blue)."""
    import dataclasses

    import cv2
    import trimesh

    box = trimesh.creation.box(extents=(0.05, 0.05, 0.06))
    box.apply_translation((0, 0, 0.03))
    ok, png = cv2.imencode(".png", np.full((8, 8, 3), (30, 30, 220), np.uint8))  # BGR: red
    spec = soft_block(name)
    return dataclasses.replace(
        spec,
        rgba=(0.1, 0.1, 0.9, 1.0),
        visual_vertices=np.asarray(box.vertices),
        visual_faces=np.asarray(box.faces),
        visual_uv=np.full((8, 2), 0.5) if textured else None,
        texture=png.tobytes() if textured else None,
    )


def test_a_deformable_renders_its_texture():
    """The flex carries the visual mesh's texture: the camera sees the texture's colour, not the rgba."""
    from simgrasp.objects.render import contact_sheet

    sheet = contact_sheet([_textured_soft_box("t", True), _textured_soft_box("p", False)], tile=96, cols=2)
    tex, plain = (sheet[40:70, c + 30 : c + 66].reshape(-1, 3).astype(float).mean(0) for c in (0, 96))
    assert tex[0] > 2 * tex[2], tex  # red
    assert plain[2] > 2 * plain[0], plain  # the rgba's blue


@pytest.mark.sim
def test_the_texture_does_not_touch_the_physics():
    """Texture coordinates are render-only: the same squeeze gives the same state bit for bit."""
    states = []
    for textured in (True, False):
        c = Cell([_textured_soft_box("soft", textured)])
        try:
            c.reset()
            c.set_object_pose("soft", (X, Y, c.resting_height("soft") + 0.001))
            c.settle(0.5)
            out = c.execute(WorldGrasp(np.array([X, Y, 0.03]), 0.0, 0.075, 0.02), "soft")
            states.append((np.array(c.data.qpos), np.array(c.data.flexvert_xpos), out.max_strain))
        finally:
            c.close()
    np.testing.assert_array_equal(states[0][0], states[1][0])
    np.testing.assert_array_equal(states[0][1], states[1][1])
    assert states[0][2] == states[1][2]


def test_side_scenes_integrate_as_the_cell():
    """physics_spec (object settling checks) reads the workcell's options: the same as the cell's model."""
    from simgrasp.objects.mjcf import physics_spec

    side = physics_spec().compile().opt
    c = Cell([soft_block()])
    try:
        cell = c.model.opt
        for f in ("timestep", "integrator", "cone", "impratio", "noslip_iterations", "solver", "iterations"):
            assert getattr(side, f) == getattr(cell, f), f
        assert physics_spec().compile().narena == c.model.narena  # the arena too
    finally:
        c.close()


@pytest.mark.sim
@pytest.mark.slow
def test_a_full_close_into_a_stacking_cup_does_not_overflow_the_arena():
    """Regression (single-edinet-fixed-ycb50, trial 065-i_cups-p09): the jaws closing fully inside a flex cup
    made so many contacts that mj_narrowphase ran out of MuJoCo's default 15 MB arena (a sim_error)."""
    from simgrasp.objects.library import load_object_set

    cup = next(o for o in load_object_set("ycb50") if o.name == "065-i_cups")
    c = Cell([cup])
    try:
        c.reset()
        c.set_object_pose(cup.name, (0.374137, 0.04301, 0.038318), (0.591105, 0.000703, -0.00071, 0.806594))
        assert c.settle(1.0)
        out = c.execute(WorldGrasp(np.array([0.370268, 0.045715, 0.011838]), 0.255849, 0.08, 0.0), cup.name)
    finally:
        c.close()
    assert not out.sim_error, out.extra
