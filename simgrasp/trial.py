"""One seeded single-object trial: place, settle, observe, plan, execute.

Shared by ``simgrasp trial``, ``experiments/oracle_primitives`` and
``benchmarks/bench_cell.py`` so that all three run exactly the same thing.
The seed fixes the object's pose; the physics is deterministic, so the same
seed gives the same outcome field for field (wall time aside).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from simgrasp.bench.facts import object_facts, snapshot
from simgrasp.cell.placement import place_single
from simgrasp.errors import SimulationError
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.spec import ObjectSpec
from simgrasp.observation import Observation, perceive, plan
from simgrasp.outcome import Outcome
from simgrasp.policies.base import DEFAULT_MU
from simgrasp.policies.registry import build_policy, resolve_policy
from simgrasp.selection import DEFAULT_MAX_CANDIDATES, choose
from simgrasp.sensors import make_cell


@dataclass
class TrialResult:
    outcome: Outcome
    grasp: WorldGrasp | None
    observation: Observation
    pose: tuple[np.ndarray, np.ndarray]


def make_policy(policy, mu: float = DEFAULT_MU, checkpoint: str | None = None, settings: dict | None = None):
    """A :class:`~simgrasp.policies.base.Policy` from a name (the bench's registry: oracle, networks,
    module:NAME with a plug-in class's ``settings``) or the policy itself; SimgraspError for an unknown name."""
    if not isinstance(policy, str):
        return policy

    return build_policy(resolve_policy(policy, checkpoint, settings), mu=mu)


def run_trial(obj: ObjectSpec, seed: int, policy="oracle", mu: float = DEFAULT_MU, cell=None, sensor=None,
              max_candidates: int | None = None) -> TrialResult:
    """Reset, place ``obj`` at the seeded pose, settle, render, plan and execute one grasp.

    ``policy``: a name for :func:`make_policy` or a Policy; the first of its best
    ``max_candidates`` grasps (default :data:`simgrasp.selection.DEFAULT_MAX_CANDIDATES`)
    the robot can reach is executed, as in the benchmark (:func:`simgrasp.selection.choose`).
    ``sensor``: the :class:`~simgrasp.sensors.SensorModel` the observation goes through
    (seeded by ``seed``), as in the benchmark; None = the perfect render.  A ``cell``
    passed in must have been made for the sensor's camera (:func:`simgrasp.sensors.make_cell`).
    """

    t0 = time.perf_counter()
    pol = make_policy(policy, mu)
    if cell is None:

        cell = make_cell([obj], sensor)
    name = obj.name
    cell.reset()
    rng = np.random.default_rng(seed)
    try:
        # The same placement as ``simgrasp bench single``: one way to put an object down.
        placed = place_single(cell, name, rng)
        pos, quat, settled = np.asarray(placed.pos), np.asarray(placed.quat), placed.settled
    except SimulationError as exc:
        pos, quat = cell.object_pose(name)
        out = Outcome(target=name, sim_error=True, error=str(exc))
        return TrialResult(out, None, cell.observe(), (pos, quat))
    obs = perceive(cell, sensor, seed)
    grasps = plan(pol, obs, cell, sensor)
    grasp = None
    if not grasps:
        out = Outcome(target=name, error=f"{getattr(pol, 'name', 'policy')} policy found no grasp on {name!r}")
    else:

        choice = choose(cell, grasps, DEFAULT_MAX_CANDIDATES if max_candidates is None else max_candidates)
        grasp = choice.grasp
        snap = snapshot(cell, [name])
        out = cell.execute(grasp, name)
        out.extra["grasp"] = grasp.to_dict()
        out.extra.update(choice.to_record(), w_o_raw=grasp.proposed_width_open, n_candidates=len(grasps),
                         **object_facts(snap, name, grasp))
    settings = getattr(pol, "settings", None)
    if getattr(pol, "plan_info", None) is not None:
        out.extra["plan_info"] = pol.plan_info
    out.extra.update({"object": name, "seed": int(seed), "policy": getattr(pol, "name", str(policy)),
                      "policy_settings": settings,
                      "mu": float(getattr(pol, "mu", mu)), "settled": bool(settled),
                      "sensor": None if sensor is None else sensor.to_dict(),
                      "pose": {"pos": [float(v) for v in pos], "quat": [float(v) for v in quat]},
                      "trial_wall_time": time.perf_counter() - t0})
    return TrialResult(out, grasp, obs, (pos, quat))
