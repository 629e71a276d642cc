"""Session 15's speed-up candidates for the benchmark cell (issue 34 item 1): contact exclusions of the robot's
body pairs that can never touch (simgrasp/reach.py), ``bench --contact-exclusions``; results identical either
way and for any worker count.  Off by default: they save no measurable CPU
(benchmarks/speedups/step_profile_exclusions.md)."""

import json

import mujoco
import numpy as np
import pytest
from helpers import S1, records

from simgrasp import embodiments, reach
from simgrasp.bench.replay import outcome_view
from simgrasp.cli import build_parser, main
from simgrasp.commands.bench import build
from simgrasp.scene import robot_exclusions, robot_spec


def _robot(name: str = embodiments.DEFAULT) -> tuple[mujoco.MjModel, int]:
    emb = embodiments.get(name)
    m = robot_spec(emb).compile()
    return m, m.body(emb.arm.base_body).id


def _distance(m: mujoco.MjModel, d: mujoco.MjData, a: str, b: str) -> float:
    ga = np.flatnonzero(m.geom_bodyid == m.body(a).id)
    gb = np.flatnonzero(m.geom_bodyid == m.body(b).id)
    return min(
        mujoco.mj_geomDistance(m, d, int(x), int(y), 1.0, None)
        for x in ga
        for y in gb
        if (m.geom_contype[x] & m.geom_conaffinity[y]) or (m.geom_contype[y] & m.geom_conaffinity[x])
    )


def test_the_panda_exclusions_are_the_rules_known_answers():
    m, root = _robot()
    pairs = reach.unreachable_pairs(m, root)
    # the shoulder (link1: one joint, its capsule's lowest point 8.3 cm above the table top; link2: joints 1 and
    # 2 only) never reaches the table, and links two joints apart never meet within their limits
    for p in [("world", "link1"), ("world", "link2"), ("link0", "link2"), ("link1", "link3"), ("link2", "link4")]:
        assert p in pairs
    # the elbow (link3: three joints from the world) can reach the table: the rule leaves it alone (MAX_JOINTS)
    assert ("world", "link3") not in pairs and ("world", "hand") not in pairs
    # the wrist's link5 and link7 come 6.5 mm close at joint 6's upper limit, and closer than the clearance once
    # the joint passes it by the limits' slack: kept
    assert ("link5", "link7") not in pairs
    d = mujoco.MjData(m)
    j6, j7 = m.joint("joint6").id, m.joint("joint7").id
    gaps = []
    for q7 in np.linspace(*m.jnt_range[j7], 61):
        d.qpos[m.jnt_qposadr[j6]] = m.jnt_range[j6][1] + reach.LIMIT_SLACK
        d.qpos[m.jnt_qposadr[j7]] = q7
        mujoco.mj_kinematics(m, d)
        gaps.append(_distance(m, d, "link5", "link7"))
    assert min(gaps) < reach.CLEARANCE
    # the fingers are not collision-checked against each other already (the hand's own exclude): not repeated
    assert ("left_finger", "right_finger") not in pairs
    assert robot_exclusions(embodiments.get()) == pairs  # what the cell builds from


@pytest.mark.slow
def test_excluded_pairs_never_come_close_at_random_configurations():
    """An independent check of the bound: at 3000 random joint configurations within the limits every excluded
    pair stays apart by more than the rule's clearance."""
    m, root = _robot()
    pairs = reach.unreachable_pairs(m, root)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    arm = [j for j in range(m.njnt) if m.body_rootid[m.jnt_bodyid[j]] == root]
    lo, hi = m.jnt_range[arm, 0], m.jnt_range[arm, 1]
    closest = {p: np.inf for p in pairs}
    for _ in range(3000):
        d.qpos[m.jnt_qposadr[arm]] = rng.uniform(lo, hi)
        mujoco.mj_kinematics(m, d)
        for p in pairs:
            closest[p] = min(closest[p], _distance(m, d, *p))
    assert min(closest.values()) > reach.CLEARANCE, closest


def test_a_second_embodiment_gets_its_own_exclusions_and_never_the_objects():
    m, root = _robot("robotiq_2f85")
    pairs = reach.unreachable_pairs(m, root)
    assert ("world", "link1") in pairs
    robot = {m.body(b).name for b in range(m.nbody) if m.body_rootid[b] == root} | {"world"}
    assert all(a in robot and b in robot for a, b in pairs)  # only the robot and the static world


def _config(tmp_path, *argv: str) -> dict:
    run = build(build_parser().parse_args([*S1, "--policy", "geometric", "--out", str(tmp_path), *argv])).config
    return run.to_dict()


@pytest.mark.slow
def test_exclusions_are_off_by_default_and_recorded_when_asked_for(tmp_path):
    # off (they save no measurable CPU): recorded as runs made before them always were (no key)
    assert "contact_exclusions" not in _config(tmp_path / "a")
    assert "contact_exclusions" not in _config(tmp_path / "b", "--no-contact-exclusions")
    assert _config(tmp_path / "c", "--contact-exclusions")["contact_exclusions"] is True


@pytest.mark.sim
def test_the_cell_model_has_the_exclusions_only_when_asked():
    from simgrasp.objects.primitives import box
    from simgrasp.simulation import Cell, CellConfig

    plain = Cell([box()]).model
    fast = Cell([box()], CellConfig(contact_exclusions=True)).model
    assert fast.nexclude == plain.nexclude + len(robot_exclusions(embodiments.get()))
    assert fast.ngeom == plain.ngeom and fast.nq == plain.nq  # nothing else differs


def _touching(m: mujoco.MjModel, d: mujoco.MjData, bodies: set[tuple[int, int]]) -> set[tuple[int, int]]:
    out = set()
    for k in range(d.ncon):
        g1, g2 = int(d.contact.geom1[k]), int(d.contact.geom2[k])
        if g1 >= 0 and g2 >= 0:
            p = tuple(sorted((int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2]))))
            if p in bodies:
                out.add(p)
    return out


@pytest.mark.sim
def test_no_excluded_pair_touches_during_a_real_grasp():
    """A trial's grasp run without the exclusions: no contact is ever made between an excluded pair."""
    from simgrasp.grasp.grasp import WorldGrasp
    from simgrasp.objects.primitives import box
    from simgrasp.simulation import Cell

    cell = Cell([box()])
    m = cell.model
    ids = {tuple(sorted((m.body(a).id, m.body(b).id))) for a, b in robot_exclusions(cell.embodiment)}
    seen: set[tuple[int, int]] = set()
    cell.step_callback = lambda: seen.update(_touching(m, cell.data, ids))
    cell.set_object_pose("box", (0.5, 0.0, cell.resting_height("box")))
    cell.settle(0.5)
    out = cell.execute(WorldGrasp(np.array([0.5, 0.0, 0.03]), 0.0, 0.08, 0.02), "box")
    assert out.success and seen == set()


@pytest.mark.sim
@pytest.mark.slow
def test_oracle_trials_are_identical_with_and_without_the_exclusions(tmp_path):
    """The ceiling oracle's single trials (its search simulates many grasps) byte for byte the same both ways, and
    for one worker and two."""
    runs = []
    for flag, workers in (("--contact-exclusions", "2"), ("--no-contact-exclusions", "1")):
        out = tmp_path / flag
        argv = [*S1, "--policy", "oracle", "--policy-arg", "budget=3", flag, "--out", str(out), "--workers", workers]
        assert main(argv) in (0, 1)
        runs.append([outcome_view(r) for r in records(out)])
    assert runs[0] == runs[1] and len(runs[0]) == 3
    cfg = json.loads((tmp_path / "--contact-exclusions" / "config.json").read_text())["run"]
    assert cfg["contact_exclusions"] is True
