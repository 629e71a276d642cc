"""Verify a candidate grasp in the physics: the label of a generated grasp is what happened here.

One trial of the benchmark's own executor (:func:`simgrasp.cell.executor.execute_grasp`: approach,
close, squeeze, lift, hold and the one outcome rule of :mod:`simgrasp.cell.rules`) with the floating
hand of a :class:`simgrasp.datagen.rig.Rig` as its carrier (:class:`HandCarrier`), from a saved scene
state, with the benchmark cell's motion parameters (:class:`simgrasp.simulation.CellConfig`):

1. the hand is placed (before any contact) at the pre-grasp, ``pregrasp_height`` above the grasp,
   yawed, the fingers open to w_o; a hand already touching something there is a failure
   (``pregrasp_collision``, as in VGN);
2. it descends in a straight line to the grasp at ``approach_speed``;
3. the gripper closes (the benchmark's force model and close mode, with the trial's grasp force)
   towards the grasp's w_c (``apply_width``'s mu * w_o) and squeezes for ``squeeze_time``;
4. the hand lifts ``lift_height`` at ``lift_speed`` and holds ``hold_time``;
5. the outcome is the executor's :class:`~simgrasp.outcome.Outcome`; the label's ``status`` is its
   status word (:func:`label_status`), with one rule of the dataset's own on top: a success that
   lifted another object more than ``max_other_rise`` with it is ``multi`` (not a single-object label).

The executor's early stops (``stop_early``) end a trial once its outcome is decided: a target nothing
touches after the squeeze cannot come up, one that has left the hand during the hold does not come back.

Every motion goes through the carrier's servos inside ``mj_step``; the scene
is reset between candidates with ``mj_setState`` (no recompile), so a
candidate's result does not depend on the ones tried before it.  Objects out
of the hand's reach that touch nothing within it are left out of a trial
(``isolate_margin``, :meth:`Rig.neighbourhood`, :meth:`Rig.isolate`): in a pile their resting contacts
would cost more than the grasp itself.

The opening the gripper needed is measured, not assumed: the finger gap at
the first step both fingers squeeze the target (``contact_width``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace

import mujoco
import numpy as np

from simgrasp import gripper
from simgrasp.cell.executor import CarrierPath, GraspMotion, execute_grasp, vertical_moves
from simgrasp.datagen.rig import Rig
from simgrasp.embodiments import default_hand
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.material import Material
from simgrasp.outcome import Outcome
from simgrasp.policies.base import DEFAULT_MU
from simgrasp.simulation import CellConfig

_CELL = CellConfig()


@dataclass(frozen=True)
class VerifyConfig:
    """Trial parameters (stored in the dataset manifest); defaults are the benchmark cell's."""

    #: The generator's w_c = mu * w_o, applied to its grasps by ``apply_width`` before they come here.
    mu: float = DEFAULT_MU
    pregrasp_height: float = _CELL.pregrasp_height
    approach_speed: float = _CELL.approach_speed
    dwell_time: float = _CELL.dwell_time
    squeeze_time: float = _CELL.squeeze_time
    lift_height: float = _CELL.lift_height
    lift_speed: float = _CELL.lift_speed
    hold_time: float = _CELL.hold_time
    #: ``--close`` (simgrasp.cell.executor.CLOSE_MODES) and the epsilons of libfranka's success window.
    close: str = _CELL.close
    epsilon: tuple[float, float] = _CELL.epsilon
    #: N; the default embodiment's default (the manifest records the number; another hand's generator passes its own).
    grasp_force: float = default_hand().default_force
    max_other_rise: float = 0.03
    # Objects whose bounding box stays farther than this (m) from the hand's footprint, and that
    # touch none of the nearer ones, are left out of the trial: the hand cannot reach them, and
    # their resting contacts would dominate the step time of a pile.  None simulates every object.
    isolate_margin: float | None = 0.03
    #: s, or None (off, the default): end a trial's lift or hold once the hand has not touched the target
    #: for this long (the executor's ``drop_stop_time``, issue 32).  The labels agree (benchmarks/
    #: bench_datagen.md) but a dropped trial's record holds an earlier final state, so it is an option:
    #: on, it is in the manifest and a resume refuses to mix it with data made without it.
    drop_stop_time: float | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        d["epsilon"] = list(self.epsilon)
        if d["drop_stop_time"] is None:  # off: the manifest of data made before the option, byte for byte
            del d["drop_stop_time"]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> VerifyConfig:
        """A manifest's ``verify`` (a field it lacks: the default; one this version dropped: ignored)."""
        names = set(cls.__dataclass_fields__)
        kw = {k: v for k, v in d.items() if k in names}
        if "epsilon" in kw:
            kw["epsilon"] = tuple(kw["epsilon"])
        return cls(**kw)

    def motion(self) -> GraspMotion:
        """The executor's motion parameters of these trials."""
        return GraspMotion.of(self)


@dataclass
class TrialResult:
    """One verification trial.  ``status`` (:func:`label_status`): the outcome's (success, damage, drop,
    slip, collision, miss, sim_error), or pregrasp_collision or multi."""

    success: bool
    status: str
    width_open: float
    contact_width: float | None
    final_width: float
    peak_force: float
    max_strain: float
    lift: float
    collision: bool
    table_contact: bool
    sim_time: float
    max_ovalisation: float  # the strains of simgrasp.cell.deform.StrainMonitor (Outcome's)
    max_indentation: float
    #: ``--close force``: whether libfranka's epsilon check would have passed (None, not written: position).
    franka_grasp_ok: bool | None = None
    #: The executor's whole record of the trial (not in :meth:`to_dict`: a label keeps the fields above).
    outcome: Outcome | None = field(default=None, compare=False, repr=False)

    def to_dict(self) -> dict:
        out = {}
        for k, v in asdict(self).items():
            if k == "outcome" or (k == "franka_grasp_ok" and v is None):
                continue
            if isinstance(v, float):
                v = round(v, 6) if np.isfinite(v) else None
            out[k] = v
        return out


def verify_grasp(
    rig: Rig, state: np.ndarray, target: str, grasp: WorldGrasp, cfg: VerifyConfig | None = None
) -> TrialResult:
    """Run one grasp trial from ``state`` (see the module doc); the rig is left in the final state.

    ``grasp`` carries the widths to execute (``Policy.plan`` / ``apply_width`` set them: w_c = mu * w_o).
    """
    cfg = cfg or VerifyConfig()
    position, yaw = grasp.position, float(grasp.yaw)
    rig.isolate(None)
    rig.set_state(state)
    if cfg.isolate_margin is not None:
        rig.isolate(rig.neighbourhood(position, yaw, cfg.isolate_margin))
        mujoco.mj_forward(rig.model, rig.data)
    w_o = float(np.clip(grasp.width_open, 0.0, rig.hand.max_width))
    gripper.set_grasp_force(rig.model, cfg.grasp_force, rig.hand)
    try:
        out = execute_grasp(
            HandCarrier(rig),
            replace(grasp, width_open=w_o),
            target,
            cfg.motion(),
            stop_early=True,
            drop_stop_time=cfg.drop_stop_time,
        )
        return _result(out, w_o, cfg)
    finally:
        rig.isolate(None)


def label_status(out: Outcome, max_other_rise: float) -> str:
    """The label's status word of an executed trial: the outcome's, ``pregrasp_collision`` for a hand
    that touched something before its approach, ``multi`` for a success that lifted a neighbour too."""
    if out.extra.get("pregrasp_collision"):
        return "pregrasp_collision"
    if out.success and out.extra.get("other_rise", 0.0) > max_other_rise:
        return "multi"
    return out.status


def _result(out: Outcome, width_open: float, cfg: VerifyConfig) -> TrialResult:
    status = label_status(out, cfg.max_other_rise)
    cw = out.extra.get("contact_width")
    return TrialResult(
        status == "success",
        status,
        width_open,
        None if cw is None else float(cw),
        out.final_width,
        float(out.extra.get("peak_contact_force", 0.0)),
        out.max_strain,
        out.lift_height,
        out.collision,
        out.table_contact,
        out.sim_time,
        out.max_ovalisation,
        out.max_indentation,
        out.extra.get("franka_grasp_ok"),
        out,
    )


class HandCarrier:
    """The rig's floating hand as the executor's :class:`~simgrasp.cell.executor.Carrier`: placed at rest at
    the pre-grasp, it moves through its x, y, z and yaw slide servos (straight lines, linear in time)."""

    def __init__(self, rig: Rig) -> None:
        self.rig = rig
        self.hand = rig.hand
        self.contacts = rig.contacts
        self.strains = rig.strains
        self.materials: list[Material] = [o.spec.material for o in rig.objects]
        self.names: list[str] = [o.name for o in rig.objects]
        self.object_bodies = np.array([rig.object_bodies[n] for n in self.names], int)
        self.object_dofs = np.array([rig.model.body_dofadr[b] for b in self.object_bodies], int)
        self.grip_act = rig.gripper_act
        self.step_callback: Callable[[], None] | None = None
        self.model = rig.model
        self._local = rig.local_vertices()  # made once per rig: a trial's carrier is made per candidate
        # a trial simulates the objects the rig has not isolated (their geoms collide)
        m = rig.model
        self._active = np.array(
            [
                bool(m.geom_contype[m.body_geomadr[b] : m.body_geomadr[b] + m.body_geomnum[b]].any())
                or rig.object_flexes[i] >= 0
                and bool(m.flex_contype[rig.object_flexes[i]])
                for i, b in enumerate(self.object_bodies)
            ]
        )

    @property
    def data(self) -> mujoco.MjData:
        return self.rig.data

    def active(self) -> np.ndarray:
        return self._active

    def bottom(self, i: int) -> float:
        d, b = self.rig.data, self.object_bodies[i]
        return float((self._local[i] @ d.xmat[b].reshape(3, 3).T + d.xpos[b])[:, 2].min()) - self.rig.table_z

    def opening(self) -> float:
        return self.rig.opening()

    def jaw_axis(self) -> tuple[np.ndarray, np.ndarray]:
        return self.rig.jaw_axis()

    def pad_gap(self) -> float:
        return self.rig.pad_gap()

    def path(self, grasp: WorldGrasp, motion: GraspMotion) -> CarrierPath:
        rig = self.rig
        dt = float(rig.model.opt.timestep)
        x, y, z = (float(v) for v in grasp.position)
        yaw = float(grasp.yaw)
        z_pre = z + motion.pregrasp_height
        rig.set_hand(x, y, z_pre, yaw, float(grasp.width_open))
        mujoco.mj_forward(rig.model, rig.data)

        descent, lift = vertical_moves(x, y, z, yaw, motion, dt)
        return CarrierPath(
            rig.carrier_act,
            np.zeros((0, 4)),
            descent,
            lift,
            check_start=True,
        )
