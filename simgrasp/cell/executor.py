"""One grasp executor for every carrier of the hand: approach, close, squeeze, lift, hold, the outcome rule.

:func:`execute_grasp` runs a grasp the way the paper's robot does (sec. 7) on a :class:`Carrier`, the
thing that moves the hand: the Panda arm through IK (:class:`simgrasp.simulation.ArmCarrier`, the
benchmark's cell) or the dataset generator's floating hand on its slides
(:class:`simgrasp.datagen.verify.HandCarrier`).  A carrier only says *where* its actuators go
(:class:`CarrierPath`: a transfer to the pre-grasp, a straight descent, a straight lift, per physics
step); everything else is done here, once, for both:

1. transfer to the pre-grasp ``pregrasp_height`` above the grasp while the jaws open to w_o (a carrier
   that places its hand there at rest has no transfer, and a hand that touches anything there is a
   ``pregrasp_collision``, as in VGN);
2. the straight descent at ``approach_speed``, a dwell for the servos;
3. closing at the hand's speed (:mod:`simgrasp.closing`): ``position`` servos the jaws towards w_c with the
   force cap F_max (the paper's semantics), ``force`` commands them shut, so they close until they
   stall and then hold F_max, as libfranka's ``grasp()`` does (w_c is then only its success window,
   the epsilon check recorded in ``extra["franka_grasp_ok"]``); then ``squeeze_time`` for the squeeze;
4. the lift of ``lift_height`` at ``lift_speed`` and a ``hold_time`` hold;
5. the outcome from the one rule of :mod:`simgrasp.cell.rules` (success, damage, drop, slip, miss).

The arm and fingers move only through their servos inside ``mj_step``; nothing is teleported during
contact.  Contacts are read every physics step (:class:`~simgrasp.cell.contacts.ContactMonitor`):
``collision`` / ``table_contact`` from the start of the approach to the end of closing; forces (squeeze,
peak contact force) throughout.  The jaw-axis strain of deformables is sampled every
:data:`STRAIN_EVERY` steps while the hand holds something.  With ``target=None`` the target is the
object squeezed hardest at the end of closing (clutter: "whatever the gripper got").
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Protocol

import mujoco
import numpy as np

from simgrasp import gripper as grip
from simgrasp.cell import rules
from simgrasp.cell.contacts import LEFT, RIGHT, ContactMonitor, ContactTable, hand_contacts
from simgrasp.cell.deform import StrainMonitor
from simgrasp.closing import DEFAULT_CLOSE, FRANKA_EPSILON, check_close
from simgrasp.embodiments import HandSpec
from simgrasp.errors import SimulationError
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.objects.material import Material
from simgrasp.outcome import Outcome

#: Jaw-axis strain is sampled every this many physics steps while the hand holds something.
STRAIN_EVERY = 5
#: The target's height is checked this often (s) during lift and hold (the drop bookkeeping).
HEIGHT_EVERY = 0.05
#: Fold the contact forces of a :func:`run_steps` call once at its end (:meth:`ContactMonitor.record`)
#: rather than after every step (:meth:`ContactMonitor.update`): the same bits, a third of the cost per
#: step.  False gives the per-step loop as it was before issue 32, which tests/test_datagen_fast.py runs
#: beside this one and compares byte for byte.
DEFER_CONTACTS = True


@dataclass(frozen=True)
class GraspMotion:
    """How a grasp moves and closes (the physics is in the scene): the same for every carrier."""

    pregrasp_height: float = 0.05  # paper 7.2: "about 5 cm above the object"
    lift_height: float = 0.15
    hold_time: float = 1.0
    approach_speed: float = 0.10  # m/s, descent
    lift_speed: float = 0.15  # m/s
    dwell_time: float = 0.1  # s at pre-grasp and grasp, lets the servos converge
    squeeze_time: float = 0.3  # s after the close command, for the squeeze to build
    max_object_speed: float = 20.0  # m/s; faster = unstable simulation
    close: str = DEFAULT_CLOSE
    epsilon: tuple[float, float] = FRANKA_EPSILON

    def __post_init__(self) -> None:
        check_close(self.close)  # a typo fails here, not as a silent position close

    @classmethod
    def of(cls, config: object) -> GraspMotion:
        """The motion a config states (CellConfig, VerifyConfig): each of its fields that is a motion field;
        the others keep their defaults here."""
        return cls(**{f.name: getattr(config, f.name) for f in fields(cls) if hasattr(config, f.name)})


@dataclass
class CarrierPath:
    """Per-step targets of a carrier's actuators (``actuators``: their ids; each array (n, len(actuators))).

    ``transfer``: to the pre-grasp, while the jaws open (empty: the hand was placed there at rest);
    ``descent`` and ``lift``: the straight moves.  ``check_start``: a hand touching anything before
    the approach is a ``pregrasp_collision`` (a carrier that placed its hand there).
    """

    actuators: np.ndarray
    transfer: np.ndarray
    descent: np.ndarray
    lift: np.ndarray
    check_start: bool = False
    extra: dict = field(default_factory=dict)


def vertical_moves(
    x: float, y: float, z: float, yaw: float, motion: GraspMotion, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """(descent, lift) of a hand carried on (x, y, z, yaw) servos: the straight descent from the pre-grasp
    ``pregrasp_height`` above the grasp at ``approach_speed`` and the straight lift of ``lift_height`` at
    ``lift_speed``, per physics step, linear in time (the floating carriers')."""

    def line(z0: float, z1: float, n: int) -> np.ndarray:
        return np.array([(x, y, zz, yaw) for zz in np.linspace(z0, z1, n + 1)[1:]])

    n_down = max(1, int(np.ceil(motion.pregrasp_height / (motion.approach_speed * dt))))
    n_up = max(1, int(np.ceil(motion.lift_height / (motion.lift_speed * dt))))
    return line(z + motion.pregrasp_height, z, n_down), line(z, z + motion.lift_height, n_up)


class Carrier(Protocol):
    """What moves the hand, and what :func:`execute_grasp` reads of its scene."""

    hand: HandSpec
    contacts: ContactTable
    strains: StrainMonitor
    materials: list[Material]
    names: list[str]
    object_bodies: np.ndarray  # body id per object index
    object_dofs: np.ndarray  # dof address of each object's free joint
    grip_act: int
    step_callback: Callable[[], None] | None

    @property
    def model(self) -> mujoco.MjModel: ...

    @property
    def data(self) -> mujoco.MjData: ...

    def active(self) -> np.ndarray:
        """(n_obj,) bool: the objects in the scene now."""
        ...

    def bottom(self, i: int) -> float:
        """Height of object ``i``'s lowest point above the table (m)."""
        ...

    def opening(self) -> float: ...

    def jaw_axis(self) -> tuple[np.ndarray, np.ndarray]: ...

    def pad_gap(self) -> float: ...

    def path(self, grasp: WorldGrasp, motion: GraspMotion) -> CarrierPath | str:
        """The carrier's moves for ``grasp`` from where it is now, or why it cannot make them."""
        ...


def run_steps(
    c: Carrier,
    n: int,
    targets: np.ndarray | None = None,
    actuators: np.ndarray | None = None,
    grip_cmd: np.ndarray | None = None,
    mon: ContactMonitor | None = None,
    collide: bool = False,
    watch: bool = False,
    strain: bool = False,
    after_step: Callable[[], None] | None = None,
    fold: bool = True,
) -> None:
    """Step ``n`` times, feeding per-step carrier targets (n', k) to ``actuators`` and gripper commands (n'',).

    Targets shorter than ``n`` hold their last value.  ``collide``: record robot contacts with objects /
    the table.  ``watch``: record contact forces.  ``strain``: sample the deformables' jaw-axis strain
    every :data:`STRAIN_EVERY` steps (and at the last).  ``after_step``: called after each step's readings
    (``mon`` is folded at the end of the call: a callback reads a step through
    :meth:`ContactMonitor.squeeze_now`).  ``fold=False`` leaves that to the caller (``mon.flush()``): the
    lift and hold run in short pieces for their height checks, and nothing reads the monitor between them.
    """
    m, d = c.model, c.data
    ctrl = d.ctrl
    grip_act = c.grip_act
    na = 0 if targets is None else len(targets)
    ng = 0 if grip_cmd is None else len(grip_cmd)
    cb = c.step_callback
    strain = strain and c.strains.any
    active = c.active() if strain else None
    defer = DEFER_CONTACTS and watch
    for i in range(n):
        if i < na:
            ctrl[actuators] = targets[i]  # type: ignore[index]
        if i < ng:
            ctrl[grip_act] = grip_cmd[i]  # type: ignore[index]
        mujoco.mj_step(m, d)
        if cb is not None:
            cb()
        if mon is not None:
            if defer:
                mon.record(d, collide)
            else:
                mon.update(d, collide, watch)
        if strain and (i % STRAIN_EVERY == 0 or i == n - 1):
            point, axis = c.jaw_axis()
            c.strains.update(d, active, point, axis, c.pad_gap())  # type: ignore[arg-type]
        if after_step is not None:
            after_step()
    if mon is not None and fold:
        mon.flush()


def check_state(c: Carrier, max_object_speed: float) -> None:
    """SimulationError on NaN, a bad acceleration or an object faster than ``max_object_speed``."""
    d = c.data
    if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number or not np.all(np.isfinite(d.qpos)):
        raise SimulationError(f"simulation unstable at t={d.time:.3f} s (NaN or bad acceleration)")
    act = c.active()
    if act.any():
        v = np.array([d.qvel[a : a + 3] for a in c.object_dofs[act]])
        if np.max(np.linalg.norm(v, axis=1)) > max_object_speed:
            raise SimulationError(
                f"simulation unstable at t={d.time:.3f} s (object faster than {max_object_speed} m/s)"
            )


def execute_grasp(
    c: Carrier,
    grasp: WorldGrasp,
    target: str | None,
    motion: GraspMotion,
    stop_when_damaged: bool = False,
    stop_early: bool = False,
    drop_stop_time: float | None = None,
) -> Outcome:
    """Run one grasp on carrier ``c`` and return its outcome (never raises for a bad grasp).

    ``stop_when_damaged``: end the grasp as soon as closing has damaged an object (the outcome is then a
    failure whatever follows: strain and force peaks only grow); the outcome says ``stopped``.
    ``stop_early``: also end it when the outcome is decided (a target no finger touches after the
    squeeze cannot come up; a target that has left the fingers during the hold does not come back),
    for a verifier that needs only the outcome (``extra["stopped"]`` says which).
    ``drop_stop_time`` (s, None: off): also end the lift or the hold once the hand has touched the target at
    none of the height checks (every :data:`HEIGHT_EVERY`) of this long a span: a dropped target is not
    picked up again, and without fingers on it the outcome rule cannot call it held.  The outcome stays
    a failure, but its final state is an earlier one (the record's final width, lift, sim time differ).
    """
    t0 = time.perf_counter()
    sim0 = c.data.time
    out = Outcome(target=target)
    try:
        _execute(c, grasp, target, motion, out, stop_when_damaged, stop_early, drop_stop_time)
    except (SimulationError, mujoco.FatalError) as exc:
        out.sim_error, out.success, out.error = True, False, str(exc)
    except (KeyError, ValueError) as exc:
        out.error = f"{type(exc).__name__}: {exc}"
        out.ik_failure = True
    out.sim_time = float(c.data.time - sim0)
    out.wall_time = time.perf_counter() - t0
    return out


def damaged(c: Carrier, mon: ContactMonitor) -> np.ndarray:
    """(n_obj,) bool: the one damage rule (:func:`simgrasp.cell.rules.is_damaged`) for every object."""
    return np.array(
        [
            rules.is_damaged(mat, c.strains.max_ovalisation[k], c.strains.max_indentation[k], mon.peak_force[k])
            for k, mat in enumerate(c.materials)
        ]
    )


def _index(c: Carrier, name: str) -> int:
    names = list(c.names)
    if name not in names:
        raise KeyError(f"no object {name!r} in the scene (have {', '.join(names)})")
    return names.index(name)


def _execute(
    c: Carrier,
    grasp: WorldGrasp,
    target: str | None,
    motion: GraspMotion,
    out: Outcome,
    stop_when_damaged: bool,
    stop_early: bool,
    drop_stop_time: float | None = None,
) -> None:
    dt = float(c.model.opt.timestep)
    ti = None if target is None else _index(c, target)
    path = c.path(grasp, motion)
    if isinstance(path, str):
        out.ik_failure, out.error = True, path
        return
    out.extra.update(path.extra)
    wo, wc = float(grasp.width_open), float(grasp.width_close)
    out.grasp_force = float(-c.model.actuator_forcerange[c.grip_act][0])
    if path.check_start:
        _, other, tab, anyc = hand_contacts(c.contacts, c.data, -1 if ti is None else ti)
        if anyc:
            out.collision, out.table_contact = bool(other), bool(tab)
            out.extra["pregrasp_collision"] = True
            out.error = "the hand touches something at the pre-grasp"
            return
    mon = ContactMonitor(c.contacts)
    c.strains.reset()
    # where every object lay before the grasp: the rule's rise and tilt are measured from here
    bodies = c.object_bodies
    com0 = c.data.xipos[bodies].copy()
    up0 = c.data.xmat[bodies].reshape(-1, 3, 3)[:, :, 2].copy()
    dwell = int(round(motion.dwell_time / dt))
    acts = path.actuators
    speed = c.hand.closing_speed

    # 1. transfer to the pre-grasp while opening to w_o; wait for the jaws.
    if len(path.transfer):
        g_open = grip.width_ramp(c.opening(), wo, dt, speed)
        run_steps(c, max(len(path.transfer), len(g_open)) + dwell, path.transfer, acts, g_open, mon, True, True)
        check_state(c, motion.max_object_speed)
    # 2. straight descent.
    run_steps(c, len(path.descent) + dwell, path.descent, acts, None, mon, True, True)
    check_state(c, motion.max_object_speed)
    # 3. close at the hand's speed (towards w_c, or shut: the close mode), let the squeeze build.
    g_close = grip.width_ramp(wo, wc if motion.close == "position" else 0.0, dt, speed)
    contact_width: float | None = None
    n_close = len(g_close) + int(round(motion.squeeze_time / dt))
    note: Callable[[], None] | None = None
    if ti is not None:
        target_i = ti

        def _note() -> None:  # the gap when both fingers first squeeze the target: the opening it needed
            nonlocal contact_width
            if contact_width is None and mon.squeeze_now(target_i) > 0.0:
                contact_width = c.opening()

        note = _note

    run_steps(c, n_close, None, None, g_close, mon, True, True, strain=True, after_step=note)
    check_state(c, motion.max_object_speed)
    width_closed = c.opening()
    if motion.close == "force":
        eps_in, eps_out = motion.epsilon
        out.extra["close"] = "force"
        out.extra["franka_grasp_ok"] = bool(wc - eps_in < width_closed < wc + eps_out)
    if contact_width is not None:
        out.extra["contact_width"] = float(contact_width)
    if stop_when_damaged and damaged(c, mon).any():
        out.damage, out.success = True, False
        out.extra["stopped"] = "damaged while closing"
        return
    squeeze_at_close = mon.squeeze.copy()
    if ti is None and squeeze_at_close.max() > 0:
        ti = int(np.argmax(squeeze_at_close))
        out.target = c.names[ti]
    z_start = None if ti is None else c.bottom(ti)  # the lowest point's rise: lift_height, max_rise
    others = np.flatnonzero(c.active())
    others = others[others != ti] if ti is not None else others
    # 4. lift and 5. hold, tracking the target's height.
    lift = path.lift
    n = len(lift)
    max_rise = com_max_rise = 0.0
    chunk = max(1, int(round(HEIGHT_EVERY / dt)))
    total = n + int(round(motion.hold_time / dt))
    if stop_early and ti is not None and ti not in c.contacts.touching_robot(c.data):
        # nothing touches the target: nothing will lift it
        out.extra["stopped"] = "not touched after closing"
        total = 0
    vgn = None
    # the drop stop in whole steps: untouched at checks this many steps apart
    drop_steps = None if drop_stop_time is None else int(round(drop_stop_time / dt))
    untouched = 0  # consecutive height checks without the hand on the target
    for s in range(0, total, chunk):
        k = min(chunk, total - s)
        run_steps(c, k, lift[s : s + k] if s < n else None, acts, None, mon, False, True, strain=True, fold=False)
        if vgn is None and s + k >= n:  # VGN checks right after its lift
            vgn = _vgn(c)
        if ti is not None and z_start is not None:
            max_rise = max(max_rise, c.bottom(ti) - z_start)
            com_max_rise = max(com_max_rise, float(c.data.xipos[bodies[ti], 2] - com0[ti, 2]))
            if stop_early and s >= n and ti not in c.contacts.touching_robot(c.data):
                out.extra["stopped"] = "left the hand during the hold"
                break
            if drop_steps is not None:
                untouched = 0 if ti in c.contacts.touching_robot(c.data) else untouched + 1
                if untouched > 1 and (untouched - 1) * chunk >= drop_steps:
                    out.extra["stopped"] = "dropped"
                    break
    mon.flush()
    check_state(c, motion.max_object_speed)
    out.extra["vgn_success"] = _vgn(c) if vgn is None else vgn
    _judge(c, out, mon, ti, z_start, max_rise, com0, up0, com_max_rise, squeeze_at_close, others)


def _vgn(c: Carrier) -> bool:
    """VGN's success now (:func:`simgrasp.cell.rules.vgn_success`): the hand touches an object, the gap is open."""
    return rules.vgn_success(bool(c.contacts.touching_robot(c.data)), c.opening(), c.hand.max_width)


def _judge(
    c: Carrier,
    out: Outcome,
    mon: ContactMonitor,
    ti: int | None,
    z_start: float | None,
    max_rise: float,
    com0: np.ndarray,
    up0: np.ndarray,
    com_max_rise: float,
    squeeze_at_close: np.ndarray,
    others: np.ndarray,
) -> None:
    """The outcome record from the trial's contacts, strains and poses (:mod:`simgrasp.cell.rules`)."""
    d, names = c.data, c.names
    out.final_width = c.opening()
    n_obj = len(names)
    not_target = np.ones(n_obj, bool)
    if ti is not None:
        not_target[ti] = False
    out.collision = bool((mon.robot_touch & not_target).any())
    out.table_contact = mon.table_touch
    dmg = damaged(c, mon)
    out.damage = bool(dmg.any())
    out.extra["damaged"] = [names[i] for i in np.flatnonzero(dmg)]
    out.extra["touched"] = [names[i] for i in np.flatnonzero(mon.robot_touch)]
    if mon.body_touch.any():  # only when it happened: records of finger-only contact stay as they were
        out.extra["touched_by_hand_or_arm"] = [names[i] for i in np.flatnonzero(mon.body_touch)]
    out.extra["squeeze_at_close"] = float(squeeze_at_close[ti]) if ti is not None else 0.0
    bodies = c.object_bodies
    if len(others):
        out.extra["other_rise"] = float(np.max(d.xipos[bodies[others], 2] - com0[others, 2]))
    if ti is None or z_start is None:
        return
    out.peak_squeeze_force = float(mon.peak_squeeze[ti])
    out.max_strain = float(c.strains.max_strain[ti])
    out.max_ovalisation = float(c.strains.max_ovalisation[ti])
    out.max_indentation = float(c.strains.max_indentation[ti])
    out.extra["peak_contact_force"] = float(mon.peak_force[ti])
    out.lift_height = float(c.bottom(ti) - z_start)
    rise = float(d.xipos[bodies[ti], 2] - com0[ti, 2])
    gripped = bool(squeeze_at_close[ti] > 0.0)
    between = c.contacts.finger_sides_on(d, ti) == {LEFT, RIGHT}
    kind = rules.grasp_class(rise, com_max_rise, gripped, between)
    out.success = bool(kind == "held" and not dmg[ti])
    out.drop, out.slip = kind == "drop", kind == "slip"
    out.extra["max_rise"] = float(max_rise)
    out.extra["com_rise"] = rise
    out.extra["com_max_rise"] = float(com_max_rise)
    out.extra["between_fingers"] = between
    out.extra["tilt_deg"] = rules.tilt_deg(up0[ti], d.xmat[bodies[ti]].reshape(3, 3)[:, 2])
