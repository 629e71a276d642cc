"""What every protocol shares: the per-worker context and one grasp attempt.

A trial function runs in a worker process and gets only its ``TrialSpec``;
``spec.params["context"]`` says which policy, objects, mu and width mode the
run uses.  Building the policy (a network) and loading the object set is done
once per worker process and cached here; every trial then starts from a
freshly reset cell and its own seed, so a worker's history cannot leak into
a result (checked by the tests: 1 and 2 workers give identical records).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import re
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from simgrasp.bench.config import PICTURE_RATE_FAILURE, PICTURE_RATE_SUCCESS, TrialContext
from simgrasp.bench.facts import aimed_at, object_facts, snapshot
from simgrasp.bench.pictures import save_observation
from simgrasp.bench.record import Attempt, rounded
from simgrasp.closing import close_of
from simgrasp.errors import PolicyError, SimgraspError
from simgrasp.grasp.clearance import ClearanceConfig
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.grasp.world import to_image
from simgrasp.observation import Observation, perceive, plan
from simgrasp.policies.base import MAX_OPENING
from simgrasp.policies.registry import build_policy
from simgrasp.policies.wrappers import FingerCheck, Suppressed
from simgrasp.runner import derive_seed
from simgrasp.selection import choose

if TYPE_CHECKING:  # the simulation loads MuJoCo and the sensors OpenCV: `simgrasp --help` loads this module
    from simgrasp.objects.spec import ObjectSpec
    from simgrasp.sensors import SensorModel
    from simgrasp.simulation import Cell, CellConfig

# The simulator, sensors and policies are imported inside the functions: the CLI reaches this module
# (through the protocols' defaults) when it starts, and a worker needs them only once it runs a trial.

__all__ = [
    "PICTURE_RATE_FAILURE",
    "PICTURE_RATE_SUCCESS",
    "Attempt",
    "Planner",
    "WorkerContext",
    "attempt",
    "context",
    "guarded",
    "load_objects",
    "picture_wanted",
    "planner",
    "policy_error",
    "rounded",
    "safe_name",
]


class Planner(Protocol):
    """What a protocol asks of a policy: grasps for an observation, best first (a replay's recorded policy too)."""

    def plan(self, obs: Observation, cell: Cell) -> list[WorldGrasp]: ...


def safe_name(text: str) -> str:
    """A file-name-safe version of a trial id or object name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def load_objects(name_or_dir: str) -> list:
    """The object set behind ``--set NAME`` / ``--objects DIR`` (one-line error if it cannot be loaded)."""
    from simgrasp.objects.library import load_object_set  # lazy: trimesh, scipy and MuJoCo (~1.5 s)

    try:
        objs = list(load_object_set(name_or_dir))
    except SimgraspError:
        raise
    except (FileNotFoundError, KeyError, ValueError) as exc:
        raise SimgraspError(f"cannot load object set {name_or_dir!r}: {exc}") from None
    if not objs:
        raise SimgraspError(f"object set {name_or_dir!r} is empty")
    return objs


@dataclass
class WorkerContext:
    """The policy and objects of one run, built once per worker process."""

    key: str
    params: TrialContext
    policy: Planner
    objects: dict[str, ObjectSpec]
    cells: dict[str, Cell] = field(default_factory=dict)
    #: The trial's film-state recorder while one records (:func:`simgrasp.bench.film_states.recording`).
    recorder: Any = None

    @property
    def cell_config(self) -> CellConfig:
        """The cell's configuration for this run (its grasp force, island sleeping, contact exclusions)."""
        from simgrasp.simulation import CellConfig  # lazy: MuJoCo (see TYPE_CHECKING)

        mode, epsilon = close_of(self.params.close)
        return CellConfig(
            grasp_force=self.params.force,
            sleep=self.params.sleep,
            embodiment=self.params.embodiment_name,
            close=mode,
            epsilon=epsilon,
            contact_exclusions=self.params.contact_exclusions,
        )

    @property
    def sensor(self) -> SensorModel:
        """The run's :class:`~simgrasp.sensors.SensorModel` (a run config without one: the default)."""
        return self.params.sensor_model

    @property
    def max_candidates(self) -> int:
        """How many of the policy's grasps may be tried in order (:mod:`simgrasp.selection`)."""
        return self.params.candidates

    @property
    def policy_settings(self) -> dict | None:
        return self.params.policy.settings

    @property
    def pictures(self) -> Path | None:
        d = self.params.pictures_dir
        return Path(d) if d else None


_CONTEXTS: dict[str, WorkerContext] = {}


def context(params: dict) -> WorkerContext:
    """The cached :class:`WorkerContext` for ``params`` (a :class:`TrialContext` as a spec carries it)."""
    key = json.dumps(params, sort_keys=True)
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        tc = TrialContext.from_dict(params)
        objects = {o.name: o for o in load_objects(tc.objects)}
        if len(_CONTEXTS) > 8:  # a mu sweep makes one per mu; never let them pile up
            _CONTEXTS.clear()
        ctx = _CONTEXTS[key] = WorkerContext(key, tc, planner(tc), objects)
    return ctx


def planner(tc: TrialContext) -> Planner:
    """The policy a worker runs for ``tc``: built from its spec, with the run's wrappers (``--suppress-failed``,
    ``--check-fingers``)."""
    # a detector's cut comes before the conversion (simgrasp.policies.image)
    policy: Planner = build_policy(
        tc.policy, mu=tc.mu, width=tc.width, source=tc.policy_source, max_candidates=tc.candidates
    )
    if tc.suppress_failed:
        policy = with_suppression(policy)
    if tc.check_fingers:
        policy = with_finger_check(policy, tc.clearance)
    return policy


def with_suppression(policy: Planner) -> Planner:
    """``policy`` leaving out the image regions of failed grasps (``--suppress-failed``: the
    :class:`~simgrasp.policies.wrappers.Suppressed` wrapper; one-line error for a policy without the
    capabilities)."""
    return Suppressed(policy)


def with_finger_check(policy: Planner, settings: dict[str, Any] | None = None) -> Planner:
    """``policy`` trying last the grasps whose open fingers or housing would land on the observed surface
    (``--check-fingers``, :mod:`simgrasp.grasp.clearance`: the :class:`~simgrasp.policies.wrappers.FingerCheck`
    wrapper); one-line error for a policy without the capabilities.

    ``settings``: the run's recorded :class:`~simgrasp.grasp.clearance.ClearanceConfig`; a run recorded
    without them was made before the housing was checked and is replayed as made (fingers only).
    """
    try:
        config = ClearanceConfig(**settings) if settings is not None else ClearanceConfig(housing=False)
    except TypeError as exc:
        raise SimgraspError(f"the run's finger-check settings are not simgrasp's ({exc})") from None
    return FingerCheck(policy, config)


def guarded(meta: dict[str, Any], fn: Callable[..., dict[str, Any]], *args: object) -> dict[str, Any]:
    """``fn(*args)`` with ``meta`` (object, pose...) added; a crash becomes a recorded failure.

    The runner records crashes too, but without knowing the trial's object;
    here the record keeps it, so per-object tables stay right.  Bad input
    (SimgraspError) still stops the run.
    """
    try:
        rec = fn(*args)
    except SimgraspError:
        raise
    except Exception as exc:  # noqa: BLE001 - one broken trial must not lose the run
        rec = {
            "success": False,
            "sim_error": True,
            "crash": True,
            "status": "crash",
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=6),
        }
    rec.update(meta)
    return rec


def picture_wanted(seed: int, success: bool, params: TrialContext) -> bool:
    """Deterministic sample (from the trial seed) of the attempts whose pictures are kept."""
    u = derive_seed(seed, "picture") / 2.0**32
    return u < (params.picture_rate_success if success else params.picture_rate_failure)


def policy_error(exc: BaseException, target: str | None) -> Attempt:
    """The attempt whose policy raised (or broke its contract: :class:`PolicyError`).

    ``sys.exit()`` and ``KeyboardInterrupt`` raised by a detector land here too:
    they end that trial, not the run.
    """
    msg = str(exc) if isinstance(exc, PolicyError) else f"{type(exc).__name__}: {exc}"
    return Attempt(
        target, policy_error=msg, traceback=traceback.format_exc(limit=-10)
    )  # the innermost frames: the detector's


def attempt(
    ctx: WorkerContext,
    cell: Cell,
    target: str | None,
    seed: int,
    pic_id: str,
    calib_seed: int | None = None,
    history: list[dict] | None = None,
) -> Attempt:
    """Observe through the run's sensor model, plan, execute the first reachable grasp.

    Of the policy's grasps (best first) the first of ``ctx.max_candidates`` that the cell can
    reach is executed (:func:`simgrasp.selection.choose`); the attempt keeps the cell's
    :class:`~simgrasp.outcome.Outcome` and, for the record, the grasp's ``rank``, why
    the ones before it were ``skipped``, the policy's own opening before the hand's clip
    (``w_o_raw``, ``w_o_clip``), the plug-in's settings, and the grasped object's pose and
    width across the executed grasp line (:mod:`simgrasp.bench.facts`).

    ``target``: the object whose lift counts as success; None (clutter, where
    an image policy does not say which object it aims at) lets the cell take
    the object the jaws squeeze hardest at the end of closing.  ``seed`` seeds
    the depth noise; ``calib_seed`` (default ``seed``) the calibration error,
    which a clutter episode keeps for all its attempts (one cell, one calibration).
    ``history``: the episode's earlier attempt records, for a policy that uses them
    (:mod:`simgrasp.policies.suppress`); the protocol passes them and nothing more.
    """
    sensor = ctx.sensor
    obs = perceive(cell, sensor, seed, calib_seed)
    if ctx.recorder is not None:  # where a filmed replay's on_plan takes its first frame
        ctx.recorder.begin(cell, obs.camera)
    t0 = time.perf_counter()
    try:
        grasps = plan(ctx.policy, obs, cell, sensor, history=history)
    except SimgraspError:
        raise
    except (Exception, SystemExit, KeyboardInterrupt) as exc:  # noqa: BLE001 - the policy's failure, not the run's
        if isinstance(exc, KeyboardInterrupt) and mp.parent_process() is None:
            raise  # in the main process (workers=0) it is the user's Ctrl-C
        return policy_error(exc, target)
    plan_time = time.perf_counter() - t0
    # what a searching policy (the ceiling oracle) did
    out = Attempt(
        target,
        plan_time=round(plan_time, 6),
        plan_info=getattr(ctx.policy, "plan_info", None),
        invalid=getattr(ctx.policy, "invalid", None),
    )
    if not grasps:
        return out
    choice = choose(cell, grasps, ctx.max_candidates)
    g = choice.grasp
    snap = snapshot(
        cell, [target] if target is not None else [n for n in cell.active_objects() if cell.in_workspace(n)]
    )
    outcome = out.outcome = cell.execute(g, target)
    facts = out.facts
    facts["grasp"] = g.to_dict()
    facts["n_candidates"] = len(grasps)
    if out.invalid is not None:  # the ones dropped on the way (simgrasp.policies.image)
        facts["invalid_grasps"] = out.invalid
    facts.update(choice.to_record())
    facts["w_o_raw"] = g.proposed_width_open
    facts["w_o_clip"] = MAX_OPENING
    facts["policy_settings"] = ctx.policy_settings
    measured = target or outcome.target or aimed_at(snap, g)
    facts.update(object_facts(snap, measured, g))
    if target is None:
        facts["object_measured"] = measured
    try:
        ig = to_image(g, obs.camera)
        facts["image_grasp"] = {k: round(float(v), 3) for k, v in vars(ig).items() if v is not None}
    except (SimgraspError, ValueError, FloatingPointError):
        ig = None
    if ig is not None and ctx.pictures is not None and picture_wanted(seed, outcome.success, ctx.params):
        facts["picture"] = save_observation(ctx.pictures / f"{safe_name(pic_id)}.obs.png", obs.rgb, ig)
    # The executed grasp at full precision: a replay (simgrasp.bench.replay) executes the very same grasp.
    out.grasp_exact = g.to_dict()
    return out
