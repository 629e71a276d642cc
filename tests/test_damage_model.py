"""Damage where the material yields: the body's ovalisation, not a wall's local indentation under a pad;
elastomeric foams recover from any squeeze the hand can give."""

import numpy as np
import pytest

from simgrasp.cell import rules
from simgrasp.cell.deform import trilinear_map
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.household import load_household50
from simgrasp.objects.library import load_object_set
from simgrasp.objects.material import DEFORMABLE, Material, flattening_strain
from simgrasp.simulation import Cell

SHELL = Material(DEFORMABLE, "test shell", stiffness=500.0, yield_strain=0.2, source="test values")
FOAM = Material(DEFORMABLE, "test foam", stiffness=500.0, yield_strain=None, recovers=True, source="test values")
X, Y = 0.5, 0.0


def test_a_shell_is_damaged_by_ovalisation_past_yield_and_a_foam_never():
    assert not rules.is_damaged(SHELL, 0.19, 0.0, 40.0)
    assert rules.is_damaged(SHELL, 0.21, 0.0, 40.0)
    assert not rules.is_damaged(FOAM, 0.95, 0.95, 70.0)


def test_a_pinch_damages_only_a_wall_that_flattening_yields():
    thin = Material(DEFORMABLE, "thin", stiffness=300.0, yield_strain=0.2, pinch_yields=True, source="test")
    assert not rules.is_damaged(SHELL, 0.0, 0.6, 40.0)  # a pinch of a wall it does not yield
    assert rules.is_damaged(thin, 0.0, 0.3, 40.0)
    assert not rules.is_damaged(thin, 0.0, rules.PINCH_MIN / 2, 40.0)  # pads resting on it: no pinch


def test_the_flattening_arithmetic_of_the_cards():
    assert flattening_strain(0.35e-3, 0.0305) == pytest.approx(0.0057377, rel=1e-4)
    # the paper cup's card: cup stock's 0.309 mm over twice its 33.4 mm mean radius under the pads
    assert flattening_strain(0.309e-3, 0.0334) == pytest.approx(0.004626, rel=1e-3)
    paper = next(o for o in load_household50() if o.name == "paper_cup").material
    cup_i = next(o for o in load_object_set("ycb50") if o.name == "065-i_cups").material
    assert paper.pinch_yields and "0.46 %" in paper.source and "0.38 %" in paper.source
    assert not cup_i.pinch_yields and "a pinch does not yield it" in cup_i.source


def test_a_recovering_material_has_no_yield_strain_and_says_so():
    with pytest.raises(ValueError, match="recovers"):
        Material(DEFORMABLE, "bad foam", stiffness=500.0, yield_strain=0.6, recovers=True)
    d = FOAM.to_dict()
    assert d["recovers"] is True and Material.from_dict(d) == FOAM
    assert "recovers" not in SHELL.to_dict()  # cards of yielding materials are written as before


def test_every_foam_of_the_sets_recovers_and_every_thin_wall_yields():
    objs = load_object_set("ycb50") + load_household50()
    soft = [o for o in objs if o.material.deformable]
    foams = {o.name for o in soft if o.material.name == "polyurethane foam"}
    assert foams == {"026_sponge", "061_foam_brick", "sponge"}
    for o in soft:
        assert o.material.recovers == (o.name in foams), o.name
        assert ("Gibson & Ashby" in o.material.source) or not o.material.recovers


def _chord_strain(rest, cur, a, b):
    """Strain of the chord a-b (normalised grid coordinates) under the grid map rest -> cur."""
    xa, xb = trilinear_map(rest, cur, a), trilinear_map(rest, cur, b)
    ra, rb = trilinear_map(rest, rest, a), trilinear_map(rest, rest, b)
    return 1.0 - np.linalg.norm(xb - xa) / np.linalg.norm(rb - ra)


def test_the_trilinear_map_of_a_squashed_grid_gives_the_known_chord_strains():
    g = np.stack(np.meshgrid([0.0, 0.05], [0.0, 0.05], [0.0, 0.03, 0.06], indexing="ij"), axis=-1)
    cur = g.copy()
    cur[..., 0] *= 0.9  # squashed by 10 % along x, nothing else
    assert _chord_strain(g, cur, (0, 0.5, 0.5), (1, 0.5, 0.5)) == pytest.approx(0.1)
    assert _chord_strain(g, cur, (0.5, 0, 0.5), (0.5, 1, 0.5)) == pytest.approx(0.0)
    # across the diagonal of the square: 1 - sqrt(0.9^2 + 1) / sqrt(2)
    assert _chord_strain(g, cur, (0, 0, 0.5), (1, 1, 0.5)) == pytest.approx(1 - np.sqrt(1.81 / 2))


def _cell_with(obj):
    c = Cell([obj])
    c.reset()
    c.set_object_pose(obj.name, (X, Y, c.resting_height(obj.name) + 0.001))
    assert c.settle(1.5)
    return c


def _pinch(obj, pose, grasp):
    c = Cell([obj])
    try:
        c.reset()
        c.set_object_pose(obj.name, *pose)
        assert c.settle(1.0)
        return c.execute(grasp, obj.name)
    finally:
        c.close()


@pytest.mark.sim
@pytest.mark.slow
def test_a_40N_pinch_of_one_pp_cup_wall_lifts_the_cup_undamaged():
    """065-i's wall between the pads (one inside the cup, one outside; the ceiling oracle's grasp of
    `trial --object 065-i_cups --seed 0`, closed towards 0.5 mm, under the 1.7 mm wall, so that the jaws
    stall on it; the flex skin lies on the scan's faces since physics 3, so a 2 mm target no longer
    stalls on the wall): a pinch, not a squash of the body."""
    cup = next(o for o in load_object_set("ycb50") if o.name == "065-i_cups")
    pose = ([0.423468, -0.152241, 0.038316], [0.908849, 0.000158, 0.001028, 0.417123])
    out = _pinch(cup, pose, WorldGrasp(np.array([0.397311, -0.183953, 0.046082]), 0.560539, 0.029179, 0.0005))
    assert not out.sim_error, out.to_dict()
    # the jaws stall on the wall, short of their target, squeezing it as the done-when asks (30 N)
    assert out.final_width > 0.0005 + 0.0008 and out.peak_squeeze_force > 30.0, out.to_dict()
    assert out.max_ovalisation == 0.0 and out.max_indentation > 0.0, out.to_dict()
    assert not cup.material.pinch_yields  # 1.7 mm PP flattened: 2.0 % bending against PP's 12 % strain at yield
    assert not out.damage and out.success, out.to_dict()


@pytest.mark.sim
@pytest.mark.slow
def test_a_40N_pinch_of_a_paper_cup_wall_creases_it():
    """The paper cup's 0.309 mm wall flattened under the pads bends by 0.46 %, past paperboard's 0.38 %
    (the ceiling oracle's grasp of `trial --object paper_cup --seed 11 --mu 0.1`)."""
    cup = next(o for o in load_household50() if o.name == "paper_cup")
    pose = ([0.499742, 0.036338, 0.039], [0.393021, -3e-06, -0.0, -0.919529])
    out = _pinch(cup, pose, WorldGrasp(np.array([0.495017, 0.065796, 0.047]), -1.253886, 0.019092, 0.001909))
    assert not out.sim_error, out.to_dict()
    assert out.max_ovalisation == 0.0 and out.max_indentation > rules.PINCH_MIN, out.to_dict()
    assert cup.material.pinch_yields and out.damage, out.to_dict()


@pytest.mark.sim
@pytest.mark.slow
def test_a_paper_cup_squeezed_across_at_40N_is_damaged_by_its_ovalisation():
    cup = next(o for o in load_household50() if o.name == "paper_cup")
    c = _cell_with(cup)
    try:
        v = c.object_vertices_world(cup.name)
        g = WorldGrasp(np.array([X, Y, float(v[:, 2].max()) - 0.025]), 0.0, 0.08, 0.008)
        out = c.execute(g, cup.name)
    finally:
        c.close()
    assert not out.sim_error, out.to_dict()
    assert out.max_ovalisation > cup.material.yield_strain and out.damage, out.to_dict()
    assert out.max_indentation == 0.0  # the pads were on either side of the body throughout


def test_no_ycb_pp_cup_wall_yields_when_a_pinch_flattens_it():
    """A 40 N pinch through a 1.3-1.7 mm PP wall is not damage (issue 31): PP is ductile, and the strain a
    flattening imposes (t / 2R, 2-3.5 %) is compared with its strain at the yield point, not with yield / E."""
    cups = [o for o in load_object_set("ycb50") if o.name.startswith("065-")]
    assert len(cups) >= 4
    for cup in cups:
        m = cup.material
        assert not m.pinch_yields and "a pinch does not yield it" in m.source, (cup.name, m.source)
