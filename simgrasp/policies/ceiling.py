"""The ceiling oracle (``--policy oracle``): grasps verified in the physics before one is executed.

It has privileged access to the simulator.  For the objects on the table it
proposes candidate top-down grasps from their true geometry -- the geometric
oracle's grasps (:mod:`simgrasp.policies.oracle`) and antipodal samples of the
dataset generator's sampler (:func:`simgrasp.policies.candidates.sample_candidates`)
-- and tries them, one at a time, in the trial's own cell: the physics state
is saved (``mj_copyData``), the candidate runs with the same hand, grasp force,
motion and outcome rule as the trial (:meth:`simgrasp.simulation.Cell.execute`),
and the state is restored, so the real attempt starts from the untouched state.
MuJoCo is deterministic, so a verified grasp succeeds again when the protocol
executes it; what the oracle cannot find in its budget is what the cell does
not allow (or the sampler misses), which makes it the benchmark's measured
upper bound.

* Single object: the first verified success in the proposal order is executed
  (geometric grasps first, then samples nearest the centre of mass).
* Clutter: candidates on every object in the workspace, top of the pile first;
  of the first :attr:`CeilingConfig.clutter_successes` verified successes the
  one that moves the other objects least (summed displacement) is executed.
  The objects that failed since the episode's last success are searched last
  (:func:`search_order`): the budget goes to the rest of the pile first instead
  of to the same failing object again, which the protocol's three-failures rule
  would otherwise turn into the end of the episode.
* In clutter, no success within ``budget``: the search goes on up to
  :attr:`CeilingConfig.clutter_extended_budget` candidates before it gives up.
* In clutter, nothing verified at all: it declines (returns no grasp; the protocol ends the episode as
  "nothing graspable"), also for the last object of an episode (``history`` given).  Executing a grasp its own search saw fail would only record a failure the
  physics already showed; what it would have executed and how that verification ended are kept in
  :attr:`CeilingPolicy.plan_info` (``declined_best``), so a report can count it as a failure too.
* A single object, no success within the budget: the candidate that lifted
  its object highest goes first (it fails, honestly recorded).
* The samples include grasps on one wall or the rim of a hollow object (``walls``,
  :func:`simgrasp.policies.candidates.sample_candidates`): a cup wider than the hand has no other.

What it did is in :attr:`CeilingPolicy.plan_info` (candidates proposed and
simulated, the chosen one's disturbance), which the protocol records.
The widths follow the protocol's rule (:func:`simgrasp.policies.base.apply_width`):
a candidate is verified with exactly the widths the protocol will execute.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, replace
from itertools import zip_longest
from typing import Any

import numpy as np

from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.policies import labels
from simgrasp.policies.base import DEFAULT_MU, Policy, apply_width, max_opening_of
from simgrasp.policies.oracle import OracleConfig, grasps_from_parts
from simgrasp.policy_catalog import GROUND_TRUTH, HISTORY

#: Simulated candidates per attempt unless ``--policy-arg budget=N`` says otherwise.
DEFAULT_BUDGET = 12


@dataclass(frozen=True)
class CeilingConfig:
    """Search settings (recorded with each run through the policy's settings)."""

    budget: int = DEFAULT_BUDGET  # candidates simulated per attempt, at most
    samples_per_object: int = 16  # antipodal samples proposed per object
    clutter_successes: int = 2  # verified successes compared for disturbance in clutter (each costs a grasp)
    defer_failed: bool = True  # clutter: objects that failed since the last success are searched last
    # Clutter: with no verified success within ``budget``, the search goes on up to this many candidates
    # (0: stop at ``budget``).  It costs what the protocol would spend anyway: without it such an
    # attempt fails, and three of them (3 x 12 candidates) end the episode.
    clutter_extended_budget: int = 36
    # The TCP goes no deeper than this below the object's top: the Franka finger is
    # 54 mm long from the hand's palm (simgrasp/embodiments/franka_panda/hand_body.xml) and the palm must clear the top.
    max_depth_below_top: float = 0.04
    min_depth_below_top: float = 0.005


def search_order(tops: dict[str, float], history: Any = None, defer_failed: bool = True) -> list[str]:
    """The objects in the order a clutter search tries them: highest top first, except that the targets
    of the attempts that failed since the episode's last success go last (the latest failure last).

    ``tops``: each object's top height; ``history``: the episode's attempt records (oldest first).
    """
    failed: list[str] = []  # newest first
    for rec in reversed(list(history or []) if defer_failed else []):
        if rec.get("success"):
            break
        t = rec.get("target")
        if t in tops and t not in failed:
            failed.append(t)
    fresh = sorted((n for n in tops if n not in failed), key=lambda n: -tops[n])
    return fresh + failed[::-1]


def _state_seed(cell: Any, names: list[str]) -> int:
    """A seed from the objects' poses: the same state gives the same samples on any worker."""
    h = hashlib.sha256()
    for n in names:
        pos, quat = cell.object_pose(n)
        h.update(np.round(np.concatenate([pos, quat]), 6).tobytes())
    return int.from_bytes(h.digest()[:8], "little")


def opening_for(width: float, geometry: OracleConfig | None = None) -> float | None:
    """The label opening rule (:func:`simgrasp.policies.labels.opening_for`: W + 2 min(10 mm, 0.25 W), at
    least 2 mm a side, capped by the hand) for an object ``width`` m across the jaws; None if it does not fit."""
    geometry = geometry or OracleConfig()
    return labels.opening_for(width, geometry) if labels.fits(width, geometry) else None


def outcome_kind(out: Any) -> str:
    """One word for a verification's outcome (the first that applies): success, sim_error, damage,
    collision, drop (slipped out during the lift), not_held (never lifted), ik_failure."""
    for kind in ("success", "sim_error", "ik_failure", "damage", "collision", "drop"):
        if getattr(out, kind, False):
            return kind
    return "not_held"


class CeilingPolicy(Policy):
    """See the module docstring."""

    name = "oracle"
    #: it searches the ground truth, in clutter in an order the episode's attempts set (search_order)
    capabilities = frozenset({GROUND_TRUTH, HISTORY})

    def __init__(self, mu: float = DEFAULT_MU, width: str = "adaptive", config: CeilingConfig | None = None) -> None:
        super().__init__(mu=mu, width=width)
        self.config = config or CeilingConfig()
        #: The oracle geometry of the default embodiment's hand; a search uses its cell's hand's.
        self.geometry = OracleConfig()
        self.plan_info: dict | None = None

    # ------------------------------------------------------------ proposals
    def _proposals(
        self, cell: Any, name: str, parts: list[np.ndarray], hulls: dict[str, list], rng: np.random.Generator
    ) -> list[WorldGrasp]:
        """Candidates on one object, most promising first: geometric ones, then samples by distance to the COM.

        ``parts``: the object's world collision parts; ``hulls``: every active object's world hulls.
        """
        # lazy: policies.candidates loads scipy and the object geometry (~1 s), and the policy registry, which
        # `simgrasp --help` loads, imports this module
        from simgrasp.policies.candidates import CandidateConfig, contacts_at, sample_candidates

        table_z = cell.workspace.table_z
        com = cell.object_com(name)
        geometry = OracleConfig.for_hand(cell.hand)  # the cell's hand: its pads, fingers and stroke
        out = list(grasps_from_parts(parts, table_z, com, geometry))
        own = hulls[name]
        obstacles = [h for o, hs in hulls.items() if o != name for h in hs]
        ccfg = CandidateConfig.for_hand(cell.hand, per_object=self.config.samples_per_object)
        top = max(float(h.points[:, 2].max()) for h in own)
        sampled = []
        # walls: a hollow object wider than the hand (a wide cup, a bowl) is held by a wall or its rim
        for c in sample_candidates(name, own, obstacles, table_z, rng, ccfg, walls=True):
            z = float(
                np.clip(
                    c.position[2],
                    max(table_z + geometry.min_tcp_height, top - self.config.max_depth_below_top),
                    top - self.config.min_depth_below_top,
                )
            )
            pos = np.array([c.position[0], c.position[1], z])
            need = contacts_at(own, pos, c.yaw, ccfg, table_z=table_z, wall=c.kind == "wall")
            if need is None:
                continue
            w_o = opening_for(need, geometry)
            if w_o is None:
                continue
            d = float(np.linalg.norm(pos[:2] - com[:2])) + 0.1 * need
            sampled.append((d, WorldGrasp(pos, float(c.yaw), w_o, w_o, quality=0.5 / (1.0 + 10.0 * d))))
        sampled.sort(key=lambda t: t[0])
        return out + [g for _, g in sampled]

    # ---------------------------------------------------------- verification
    #: the clutter search reads the episode's attempts (:func:`search_order`)
    uses_history = True

    def propose(self, obs: Any, cell: Any, history: Any = None) -> list[WorldGrasp]:
        names = [n for n in cell.active_objects() if cell.in_workspace(n)]
        info: dict[str, Any] = {
            "proposed": 0,
            "simulated": 0,
            "verified_success": 0,
            "disturbance": None,
            "outcomes": {},
            "settings": asdict(self.config),
        }
        self.plan_info = info
        if not names:
            return []
        clutter = len(cell.active_objects()) > 1
        # an attempt of a clutter episode (the protocol hands over its history) declines what no candidate
        # verified even when one object is left: the episode's rule, not the single-object trial's
        episode = clutter or history is not None
        target = None if clutter else names[0]
        rng = np.random.default_rng(_state_seed(cell, names))
        from simgrasp.policies.candidates import object_hulls  # lazy: see _proposals

        # Each object's parts and hulls once per attempt: every object is an obstacle to every other's fingers.
        parts = {n: cell.object_parts_world(n) for n in names}
        hulls = {n: object_hulls(cell.spec(n), *cell.object_pose(n)) for n in cell.active_objects()}
        tops = {n: max(float(v[:, 2].max()) for v in parts[n]) for n in names}
        order = search_order(tops, history if clutter else None, self.config.defer_failed)
        if clutter:
            info["order"] = order
        per_object = [self._proposals(cell, n, parts[n], hulls, rng) for n in order]
        # In clutter the budget is shared round robin (top of the pile first), so every object's
        # best candidates are tried before any object's tenth.
        proposals = [g for rank in zip_longest(*per_object) for g in rank if g is not None]
        info["proposed"] = len(proposals)

        snap = cell.snapshot()
        start = {n: np.array(cell.object_pose(n)[0]) for n in cell.active_objects()}
        callback, cell.step_callback = cell.step_callback, None  # a viewer or video must not see the search
        tried: list[tuple[WorldGrasp, Any, float]] = []
        try:
            limit = self.config.budget
            for g in proposals:
                if info["simulated"] >= limit:
                    if not (episode and info["verified_success"] == 0 and limit < self.config.clutter_extended_budget):
                        break
                    limit = self.config.clutter_extended_budget  # nothing verified yet: search on
                    info["extended"] = True
                executed = apply_width(g, self.width, self.mu, max_opening_of(cell))
                if cell.check_grasp(executed) is not None:  # IK / workspace: refused without simulating
                    continue
                # a grasp that damages the object while closing has failed: no need to simulate its lift
                out = cell.execute(executed, target, stop_when_damaged=True)
                info["simulated"] += 1
                moved = 0.0
                if clutter:
                    lifted = out.target
                    moved = float(
                        sum(
                            np.linalg.norm(np.array(cell.object_pose(n)[0]) - p)
                            for n, p in start.items()
                            if n != lifted
                        )
                    )
                cell.restore(snap)
                tried.append((g, out, moved))
                kind = outcome_kind(out)
                info["outcomes"][kind] = info["outcomes"].get(kind, 0) + 1
                if out.success:
                    info["verified_success"] += 1
                    # past the budget the first success is enough: the extension is for finding one
                    if not clutter or info["verified_success"] >= self.config.clutter_successes or info.get("extended"):
                        break
        finally:
            cell.restore(snap)
            cell.step_callback = callback
        wins = [t for t in tried if t[1].success]
        if wins:
            best = min(wins, key=lambda t: t[2]) if clutter else wins[0]
            info["disturbance"] = round(best[2], 6) if clutter else None
        elif tried:
            best = max(tried, key=lambda t: float(t[1].extra.get("max_rise", 0.0)))
            if episode:
                info["declined"] = True
                info["declined_best"] = {
                    "grasp": best[0].to_dict(),
                    "outcome": outcome_kind(best[1]),
                    "max_rise": round(float(best[1].extra.get("max_rise", 0.0)), 6),
                }
                return []
        else:
            return proposals  # nothing reachable was found: the protocol records why
        rest = [g for g in proposals if g is not best[0]]
        return [replace(best[0], quality=1.0)] + [replace(g, quality=min(float(g.quality), 0.99)) for g in rest]
