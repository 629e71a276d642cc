"""Real simulated grasps in the cell: oracle success, determinism, the force model, bad grasps."""
from dataclasses import replace

import numpy as np
import pytest

import simgrasp  # noqa: F401
from simgrasp import gripper
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.primitives import box, cylinder
from simgrasp.policies.oracle import OracleConfig, oracle_grasps
from simgrasp.simulation import Cell
from simgrasp.trial import run_trial


def _fields(o):
    d = o.to_dict()
    d.pop("wall_time")
    d["extra"].pop("trial_wall_time", None)
    return d


@pytest.fixture(scope="module")
def box_cell():
    cell = Cell([box()])
    yield cell
    cell.close()


def _place_box(cell, x=0.5, y=0.05, yaw=0.3, name="box"):
    q = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
    cell.set_object_pose(name, (x, y, cell.resting_height(name, q)), q)
    assert cell.settle(1.0)


def test_oracle_grasp_succeeds_and_same_seed_gives_same_outcome(box_cell):
    a = run_trial(box_cell.spec("box"), seed=0, cell=box_cell).outcome
    assert a.success, a.to_dict()
    assert not (a.collision or a.drop or a.damage or a.ik_failure or a.sim_error)
    assert a.lift_height > 0.12 and 0.045 < a.final_width < 0.051  # jaws stopped on the 5 cm box
    b = run_trial(box(), seed=0).outcome  # a fresh cell (model from the cache)
    c = run_trial(box_cell.spec("box"), seed=0, cell=box_cell).outcome  # the reused cell
    assert _fields(a) == _fields(b) == _fields(c)
    assert _fields(run_trial(box_cell.spec("box"), seed=1, cell=box_cell).outcome) != _fields(a)


def test_squeeze_follows_the_force_model(box_cell):
    """Static squeeze = KP * (contact width - w_c), capped at the 70 N limit; too wide a w_c holds nothing."""
    box_cell.reset()
    _place_box(box_cell)
    [(_, g)] = oracle_grasps(box_cell, "box", OracleConfig(mu=0.5))
    out = box_cell.execute(g, "box")
    expected = gripper.KP * (out.final_width - g.width_close)
    assert out.success and out.extra["squeeze_at_close"] == pytest.approx(expected, rel=0.1)
    box_cell.reset()
    _place_box(box_cell)
    out = box_cell.execute(replace(g, width_close=0.0), "box")
    assert out.success and out.extra["squeeze_at_close"] == pytest.approx(gripper.FORCE_LIMIT, rel=0.05)
    box_cell.reset()
    _place_box(box_cell)
    out = box_cell.execute(replace(g, width_close=0.06), "box")  # wider than the box: no squeeze
    assert not out.success and out.peak_squeeze_force < 1.0 and out.lift_height < 0.02


def test_fragile_object_is_damaged_by_a_hard_squeeze():
    cell = Cell([replace(box(), name="fragile_box", fragility=20.0)])
    try:
        _place_box(cell, name="fragile_box")
        [(_, g)] = oracle_grasps(cell, "fragile_box", OracleConfig(mu=0.2))
        out = cell.execute(g, "fragile_box")
        assert out.damage and not out.success and out.extra["damaged"] == ["fragile_box"]
        cell.reset()
        _place_box(cell, name="fragile_box")
        out = cell.execute(replace(g, width_close=0.045), "fragile_box")  # ~9 N squeeze
        assert out.success and not out.damage
    finally:
        cell.close()


def test_collision_with_a_neighbour_and_clutter_api():
    cell = Cell([box(), cylinder()])
    try:
        _place_box(cell, yaw=0.0)
        # the cylinder 4.5 cm beside the box along the jaw direction (x): the open jaw lands on it
        cell.set_object_pose("cylinder", (0.5 + 0.025 + 0.005 + 0.025, 0.05, 0.04))
        assert cell.settle(1.0)
        g = WorldGrasp(np.array([0.5, 0.05, 0.03]), 0.0, 0.08, 0.03)
        out = cell.execute(g, "box")
        assert out.collision and "cylinder" in out.extra["touched"]
        assert cell.in_workspace("cylinder")
        cell.remove_object("cylinder")
        assert not cell.in_workspace("cylinder") and cell.active_objects() == ["box"]
        assert cell.object_pose("cylinder")[0][2] > 0.5  # parked, not on the table
        # without a named target the cell takes what the jaws squeeze
        cell.reset()
        _place_box(cell, yaw=0.0)
        out = cell.execute(WorldGrasp(np.array([0.5, 0.05, 0.03]), 0.0, 0.07, 0.03))
        assert out.target == "box" and out.success and not out.collision
    finally:
        cell.close()


@pytest.mark.parametrize("grasp, words", [
    (WorldGrasp(np.array([np.nan, 0.0, 0.03]), 0.0, 0.07, 0.03), "NaN"),
    (WorldGrasp(np.array([0.5, 0.0, 0.03]), 0.0, 0.09, 0.03), "widths"),
    (WorldGrasp(np.array([0.5, 0.0, 0.03]), 0.0, 0.07, -0.01), "widths"),
    (WorldGrasp(np.array([0.5, 0.0, 0.03]), 0.0, 0.03, 0.05), "larger"),
    (WorldGrasp(np.array([1.2, 0.0, 0.03]), 0.0, 0.07, 0.03), "outside the workspace"),
    (WorldGrasp(np.array([0.5, 0.0, -0.05]), 0.0, 0.07, 0.03), "below the table"),
    (WorldGrasp(np.array([0.5, 0.0, 1.5]), 0.0, 0.07, 0.03), "IK"),  # above the reach of the arm
    (WorldGrasp("here", 0.0, 0.07, 0.03), "position"),
])
def test_bad_grasps_are_recorded_not_raised(box_cell, grasp, words):
    box_cell.reset()
    out = box_cell.execute(grasp, "box")
    assert out.ik_failure and not out.success and words in out.error
    assert out.to_dict()["status"] == "ik_failure"


def test_trial_command_json_image_and_errors(tmp_path, capsys):
    import json

    from simgrasp.cli import main

    png = tmp_path / "view.png"
    assert main(["trial", "--policy", "oracle", "--object", "box", "--seed", "0", "--json", "--image", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["status"] == "success" and out["target"] == "box"
    import cv2

    img = cv2.imread(str(png))
    assert img.shape == (480, 640, 3)
    assert main(["trial", "--object", "no_such_object"]) == 2
    assert main(["trial", "--policy", "no_such_policy"]) == 2
    assert main(["trial", "--mu", "1.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("simgrasp trial: error:") == 3 and "Traceback" not in err
