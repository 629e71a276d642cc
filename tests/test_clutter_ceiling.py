"""The ceiling oracle in clutter (issue 31 item 6): it declines an attempt no candidate verified, the report
shows GSR and DR both ways, and its sampler proposes walls and rims of thin-walled objects."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import clutter_episode

from simgrasp.objects.spec import ObjectSpec, Part


def _heavy(name: str) -> ObjectSpec:
    """A 4 x 4 x 6 cm block of 30 kg: 294 N of weight against the hand's 40 N squeeze and mu 0.8 (at most
    64 N of friction), so no grasp lifts it."""
    return ObjectSpec(name, [Part("box", size=(0.02, 0.02, 0.03))], mass=30.0, friction=0.8)


@pytest.mark.sim
@pytest.mark.slow
def test_ceiling_declines_in_clutter_when_no_candidate_verified():
    from simgrasp.policies.ceiling import CeilingConfig, CeilingPolicy
    from simgrasp.simulation import Cell

    cell = Cell([_heavy("a"), _heavy("b")])
    try:
        cell.set_object_pose("a", (0.45, 0.0, cell.resting_height("a")))
        cell.set_object_pose("b", (0.55, 0.05, cell.resting_height("b")))
        assert cell.settle(1.0)
        qpos0 = cell.data.qpos.copy()
        policy = CeilingPolicy(config=CeilingConfig(budget=2, clutter_extended_budget=0))
        assert policy.propose(None, cell) == []  # nothing verified: nothing to execute
        info = policy.plan_info
        assert info["declined"] is True and info["simulated"] == 2 and info["verified_success"] == 0
        # what it would have executed, and how that verification ended, are in the record
        assert info["declined_best"]["outcome"] in ("not_held", "drop", "collision")
        assert np.array_equal(cell.data.qpos, qpos0)  # the search left the state as it was
        # a single object is a trial, not an episode: its best failing candidate is still executed
        cell.remove_object("b")
        lone = CeilingPolicy(config=CeilingConfig(budget=2))
        assert lone.propose(None, cell) and "declined" not in (lone.plan_info or {})
        # the last object of a clutter episode (the protocol hands the policy the episode's history) is still
        # an attempt of the episode: declined too (the 024_bowl left alone was executed and failed 6 times in
        # clutter-oracle, ending two episodes by consecutive failures)
        last = CeilingPolicy(config=CeilingConfig(budget=2, clutter_extended_budget=0))
        assert last.propose(None, cell, history=[]) == [] and last.plan_info["declined"] is True
    finally:
        cell.close()


@pytest.mark.slow
def test_summary_and_report_show_gsr_and_dr_with_and_without_declining(tmp_path):
    from simgrasp.bench import protocols
    from simgrasp.bench.protocols.clutter import ceiling_lines_both_ways
    from simgrasp.cli import build_parser
    from simgrasp.commands.bench import build

    b = build(
        build_parser().parse_args(
            ["bench", "clutter", "--policy", "geometric", "--set", "primitives", "--out", str(tmp_path / "r")]
        )
    )
    recs = [clutter_episode(0, [True, True, False, True], declined=True, n=5), clutter_episode(1, [True] * 5, n=5)]
    t = protocols.get("clutter").summarize(recs, b.config)["total"]
    assert t["declined"] == 1 and t["end_reasons"]["nothing_graspable"] == 1
    # declined not counted: 8 / 9; counted as a failed attempt: 8 / 10
    assert t["grasp_success_rate"] == pytest.approx(8 / 9)
    assert t["grasp_success_rate_declines_failed"] == pytest.approx(8 / 10)
    text = "\n".join(ceiling_lines_both_ways(t))
    assert "8/9" in text and "8/10" in text and "declutter" in text
    # a run without declined attempts says nothing of it
    t2 = protocols.get("clutter").summarize([recs[1]], b.config)["total"]
    assert t2["declined"] == 0 and ceiling_lines_both_ways(t2) == []


@pytest.mark.sim
@pytest.mark.slow
def test_sampler_proposes_walls_and_rims_of_a_cup_wider_than_the_hand():
    """065-j is 102 mm across its rim and the hand opens 80 mm: above its tapered base only a wall or the rim fits
    between the fingers.  The across-the-object sampler finds at most a grasp low on the base (seed 1 of the
    stored pose: 75 mm at 33 mm up); with walls, the oracle gets several candidates, each opening on one wall
    (well under the cup's width)."""
    from simgrasp.cell.placement import place_single
    from simgrasp.objects.library import load_object_set
    from simgrasp.policies.candidates import CandidateConfig, object_hulls, sample_candidates
    from simgrasp.policies.ceiling import CeilingPolicy
    from simgrasp.simulation import Cell

    (cup,) = [o for o in load_object_set("ycb50") if o.name == "065-j_cups"]
    cell = Cell([cup])
    try:
        for seed in (0, 1):
            cell.reset()
            place_single(cell, cup.name, np.random.default_rng(seed))
            hulls = object_hulls(cell.spec(cup.name), *cell.object_pose(cup.name))
            cfg = CandidateConfig.for_hand(cell.hand, per_object=16)
            table_z = cell.workspace.table_z
            across = sample_candidates(cup.name, hulls, [], table_z, np.random.default_rng(0), cfg)
            assert len(across) <= 1 and all(c.width <= cell.hand.max_width and c.position[2] < 0.05 for c in across)
            walls = sample_candidates(cup.name, hulls, [], table_z, np.random.default_rng(0), cfg, walls=True)
            on_walls = [c for c in walls if c.kind == "wall"]
            assert len(on_walls) >= 6 and all(c.width < 0.04 for c in on_walls)
            assert len(walls) == len(on_walls) + len(across)
            props = CeilingPolicy()._proposals(
                cell, cup.name, cell.object_parts_world(cup.name), {cup.name: hulls}, np.random.default_rng(0)
            )
            assert len(props) >= 6 and all(g.width_open <= 0.045 for g in props)
    finally:
        cell.close()


@pytest.mark.sim
@pytest.mark.slow
def test_an_episode_the_ceiling_cannot_grasp_ends_nothing_graspable(tmp_path):
    """A real episode on two blocks no grasp can lift: the oracle declines its first attempt, the episode ends as
    nothing graspable with no attempt executed, and the report counts it both ways."""
    from helpers import records

    from simgrasp.cli import main
    from simgrasp.objects.store import save_object

    for name in ("a", "b"):
        save_object(_heavy(name), tmp_path / "objs")
    run = tmp_path / "run"
    argv = ["bench", "clutter", "--policy", "oracle", "--objects", str(tmp_path / "objs"), "--protocol", "vgn-pile"]
    argv += ["--policy-arg", "budget=2", "--policy-arg", "clutter_extended_budget=0", "--episodes", "1"]
    assert main([*argv, "--workers", "1", "--report-videos", "0", "--no-progress", "--out", str(run)]) == 0
    (ep,) = records(run)
    assert ep["end_reason"] == "nothing_graspable" and ep["attempts"] == 0
    assert ep["declined"]["plan_info"]["declined"] and ep["declined"]["attempt"] == 0
    report = (run / "report.md").read_text()
    assert "**Declined attempts**: in 1 episode(s)" in report and "0/1 (0.0 %)" in report
