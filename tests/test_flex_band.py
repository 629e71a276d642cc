"""The three deformables once out of the band, the household cards at the pads' height, and the flex's skin.

Known answers: the household cups' bodies under the pads, from their profiles (household50's
definitions); the flex forms the calibration stores for the foam brick, the sponge and the chips
tube, settled alone on the table (the stability check) and squeezed again in the physics.
"""

import numpy as np
import pytest

from simgrasp.objects.geometry import squeeze_width
from simgrasp.objects.household import load_household50
from simgrasp.objects.material import SQUEEZE_DEPTH


def _household(name):
    return next(o for o in load_household50() if o.name == name)


@pytest.mark.parametrize(
    "name, r_bottom, r_top, height",
    # outer wall of each profile in simgrasp/objects/household.py: (r at the base, r at the rim, height)
    [("paper_cup", 0.025, 0.036, 0.076), ("plastic_cup", 0.027, 0.038, 0.095)],
)
def test_a_household_cups_width_under_the_pads_is_its_body_there_not_its_rim(name, r_bottom, r_top, height):
    cup = _household(name)
    # the pads' band reaches up to half a pad above the squeeze height: the body's widest there
    z = height - SQUEEZE_DEPTH + 0.0085
    r = r_bottom + (r_top - r_bottom) * z / height
    # a 32-sided revolved wall: across its flats
    assert squeeze_width(cup) == pytest.approx(2 * r * np.cos(np.pi / 32), abs=2e-4)
    assert squeeze_width(cup) < 2 * r_top - 0.004


def _number(source: str, pattern: str) -> float:
    import re

    m = re.search(pattern, source)
    assert m, (pattern, source)
    return float(m.group(1))


@pytest.mark.parametrize("name", ["paper_cup", "plastic_cup"])
def test_a_household_cups_card_is_its_body_under_the_pads_with_the_walls_arithmetic(name):
    from simgrasp.objects.material import ring_stiffness

    cup = _household(name)
    src = cup.material.source
    r_out = _number(src, r"body outer radius ([\d.]+) mm") * 1e-3
    assert r_out == pytest.approx(0.5 * squeeze_width(cup), abs=1e-4)  # the stored cup's body, not its rim
    wall = _number(src, r"wall ([\d.]+) mm, radius") * 1e-3
    radius = _number(src, r"radius ([\d.]+) mm, load band") * 1e-3
    assert radius == pytest.approx(r_out - 0.5 * wall, abs=1e-5)  # Roark's R: the wall's mean radius
    young = _number(src, r"E ([\d.]+) GPa") * 1e9
    length = _number(src, r"load band ([\d.]+) mm") * 1e-3
    assert cup.material.stiffness == pytest.approx(ring_stiffness(young, wall, radius, length), rel=1e-4)
    if name == "plastic_cup":  # from its mass over polystyrene's density and the wall's area
        m, rho, area = (_number(src, p) for p in (r"= ([\d.]+) g /", r"\(([\d.]+) kg/m\^3", r"x ([\d.]+) cm\^2"))
        assert wall == pytest.approx(m * 1e-3 / (rho * area * 1e-4), rel=2e-3)
    else:  # from the cup-stock specification
        assert "Cupstock paper technical specifications" in src and wall == pytest.approx(0.309e-3)


# --------------------------------------------------------------------------- flex forms
def test_pin_layouts_pin_the_base_or_only_its_ends_along_the_long_side():
    from simgrasp.objects.mjcf import flex_pins

    assert flex_pins(2, 2, 3) == [0, 3, 6, 9]  # the default form: the base's 4 nodes
    assert flex_pins(3, 3, 3, "base") == [0, 3, 6, 9, 12, 15, 18, 21, 24]
    # node (i, j, k) is (i * ny + j) * nz + k: the rows i = 0 and 2 (long side along x), j = 0 and 2 (along y)
    assert flex_pins(3, 3, 3, "base_ends", long_axis=0) == [0, 3, 6, 18, 21, 24]
    assert flex_pins(3, 3, 3, "base_ends", long_axis=1) == [0, 6, 9, 15, 18, 24]
    with pytest.raises(ValueError, match="pin layout"):
        flex_pins(2, 2, 3, "corners")


def test_a_flex_form_is_checked_and_round_trips():
    from simgrasp.objects.flexcal import DEFAULT_FORM, FlexForm

    form = FlexForm((2, 2, 2), "base_ends")
    assert FlexForm.from_dict(form.to_dict()) == form
    assert DEFAULT_FORM == FlexForm((1, 1, 2), "base")
    for bad in ({"cells": [1, 1, 0]}, {"cells": [1, 1]}, {"cells": [1, 1, 2], "pins": "top"}):
        with pytest.raises(ValueError, match="flex"):
            FlexForm.from_dict(bad)


def _model(obj):
    import mujoco

    from simgrasp.objects import mjcf

    spec = mjcf.physics_spec()
    mjcf.add_object(spec, obj, "obj")
    model = spec.compile()
    return model, mujoco.MjData(model), mjcf.flex_id(model, "obj")


@pytest.mark.parametrize(
    "name, nodes, pinned", [("061_foam_brick", 27, 6), ("sponge", 27, 6), ("chips_can", 36, 4), ("065-a_cups", 12, 4)]
)
def test_each_deformable_is_built_with_the_flex_form_its_calibration_measured(name, nodes, pinned):
    from test_calibration import CALIBRATE

    from simgrasp.objects import flexcal
    from simgrasp.objects.library import load_object_set

    obj = next(o for o in load_object_set("ycb50") + load_household50() if o.name == name)
    assert flexcal.flex_form(obj) == CALIBRATE.form_of(name)
    model, _, flex = _model(obj)
    adr, num = model.flex_nodeadr[flex], model.flex_nodenum[flex]
    body = model.body("obj").id
    assert num == nodes
    assert int((model.flex_nodebodyid[adr : adr + num] == body).sum()) == pinned
    # the body carries the pinned nodes' share of the mass
    assert model.body_mass[body] == pytest.approx(obj.mass * pinned / nodes, rel=1e-6)


# --------------------------------------------------------------------------- the skin
def test_a_thin_walls_skin_radius_is_half_its_wall_and_a_solids_the_default():
    from simgrasp.objects import mjcf

    paper = _household("paper_cup")  # its sim wall: 2 mm (the profile's 36 -> 34 mm at the rim)
    v, _, n = mjcf._visual_flex_surface(paper)
    assert mjcf.flex_radius(v, n) == pytest.approx(0.001, abs=1.5e-4)
    sponge = next(o for o in load_household50() if o.name == "sponge")
    v = mjcf.object_vertices(sponge)
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    n = (v - centre) / np.linalg.norm(v - centre, axis=1, keepdims=True)  # a solid: no opposed face within reach
    assert mjcf.flex_radius(v, n) == mjcf.FLEX_RADIUS


@pytest.mark.parametrize("name", ["065-a_cups", "065-d_cups", "065-j_cups", "paper_cup"])
def test_a_cups_flex_skin_lies_on_its_scan_within_half_a_millimetre(name):
    """The contact surface (flex vertices plus the skin radius) against the visual surface, across x and y at the
    squeeze height: it sat 1.9-2.4 mm per side proud of the scanned cups, whose walls are thinner than two radii."""
    from simgrasp.objects.library import load_object_set

    obj = next(o for o in load_object_set("ycb50") + load_household50() if o.name == name)
    model, data, flex = _model(obj)
    import mujoco

    mujoco.mj_forward(model, data)
    from simgrasp.objects.geometry import plane_crossings

    va, vn = model.flex_vertadr[flex], model.flex_vertnum[flex]
    ea, en = model.flex_elemdataadr[flex], model.flex_elemnum[flex]
    skin = data.flexvert_xpos[va : va + vn]
    elements = model.flex_elem[ea : ea + 3 * en].reshape(-1, 3)
    scan = np.asarray(obj.visual_vertices, float)
    z = scan[:, 2].max() - SQUEEZE_DEPTH

    def extent(v, f):  # the surface's section at the squeeze height, across x and y
        return np.ptp(plane_crossings(v, f, z)[:, :2], axis=0)

    flex_extent = extent(skin, elements) + 2 * model.flex_radius[flex]
    proud = 0.5 * (flex_extent - extent(scan, np.asarray(obj.visual_faces, int)))
    assert np.all(np.abs(proud) <= 5e-4), proud


# --------------------------------------------------------------------------- in the physics
ONCE_OUT = ("061_foam_brick", "sponge", "chips_can")


def _deformable(name):
    from simgrasp.objects.library import load_object_set

    return next(o for o in load_object_set("ycb50") + load_household50() if o.name == name)


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("name", ONCE_OUT)
def test_a_finer_or_less_pinned_flex_rests_stably_on_the_table_at_the_cells_timestep(name):
    """The stability check of the new forms at 2 ms: alone on the table for 1.5 s, no MuJoCo warning, the nodes
    still (under 1 mm/s) and within 1 mm of their rest shape in the body's frame."""
    import mujoco

    from simgrasp.cell.deform import FlexNodes
    from simgrasp.datagen.rig import PlacedObject, Rig
    from simgrasp.objects.mjcf import object_vertices

    obj = _deformable(name)
    v = object_vertices(obj)
    rig = Rig([PlacedObject(obj.name, obj, np.array([0.0, 0.0, 0.0]))])
    m, d = rig.model, rig.data
    body = rig.object_bodies[obj.name]
    qadr = m.jnt_qposadr[m.body_jntadr[body]]
    d.qpos[qadr : qadr + 3] = (*rig.workspace.center[:2], rig.table_z - v[:, 2].min() + 1e-4)
    mujoco.mj_forward(m, d)
    flex = int(rig.object_flexes[0])
    nodes = FlexNodes.from_model(m, d, flex, body)
    for _ in range(int(round(1.5 / m.opt.timestep))):
        mujoco.mj_step(m, d)
    assert all(int(w.number) == 0 for w in d.warning), [int(w.number) for w in d.warning]
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    drift = np.linalg.norm(nodes.current(m, d, flex) - nodes.rest, axis=-1)
    assert drift.max() < 1e-3, drift.max()
    moving = nodes.node_bodies != body
    speed = np.linalg.norm(d.cvel[nodes.node_bodies[moving], 3:], axis=1)
    assert speed.max() < 1e-3, speed.max()


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("name", ONCE_OUT)
def test_the_pads_meet_the_card_at_both_heights_on_an_object_once_out_of_the_band(name):
    """Squeezed again in the physics with its committed form and factor, at its narrowest yaw, both heights."""
    from test_calibration import CALIBRATE

    from simgrasp.datagen import calibration as cal
    from simgrasp.embodiments import default_hand

    obj = _deformable(name)
    hand = default_hand()
    f_y = cal.card_yield_force(obj)
    top = max(hand.default_force, CALIBRATE.YIELD_MARGIN * f_y) if f_y else hand.default_force
    stroke = cal.stroke_for(obj, hand.max_width)
    yaw = cal.yaws_for(obj, stroke)[1]
    for depth in cal.depths_for(obj, hand.min_tcp_height, hand.pad_height):
        t = cal.squeeze(obj, yaw, depth, top, stroke)
        assert t.stiffness == pytest.approx(obj.material.stiffness, rel=CALIBRATE.BAND), (depth, t.stiffness)
        if f_y is not None:
            assert t.yield_force == pytest.approx(f_y, rel=CALIBRATE.BAND), (depth, t.yield_force)


# --------------------------------------------------------------------------- outcomes
def test_a_run_made_before_these_flex_changes_is_marked_and_not_resumed_into(experiment):
    """Every committed run holds some of these objects: their outcomes change, while the ycb50 cups' specifications
    (and so a run's objects digest) do not, so the physics version tells the runs apart."""
    from simgrasp.bench import identity
    from simgrasp.cell import rules

    rr = experiment("readme_results")
    before = {"run": {"grasp_force": 40.0, "grasp_depth": 0.03}, "identity": {"physics": 2}}
    assert "old physics" in rr._physics(before) and "chips tube" in rr._physics(before)
    now = {"physics": rules.PHYSICS_VERSION}
    assert identity.changes({"physics": 2}, now) == [f"grasp physics version 2 -> {rules.PHYSICS_VERSION}"]
