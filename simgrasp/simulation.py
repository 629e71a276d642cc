"""The grasping cell: objects on the table, the camera, and physical grasp execution.

:class:`Cell` owns one MuJoCo model (see :mod:`simgrasp.scene`) and one data.
Objects that are not on the table are *parked*: off the table, collisions and
gravity off, so a pile can be cleared object by object without recompiling.

:meth:`Cell.execute` runs a grasp the way the paper's robot does (sec. 7) through the one grasp
executor, :func:`simgrasp.cell.executor.execute_grasp`, with the arm as its carrier
(:class:`ArmCarrier`): from the current (home) configuration to a pre-grasp ``pregrasp_height`` above
the grasp with the jaws opened to w_o, a straight descent, closing (``close``: towards w_c, or shut
as libfranka's grasp()), a lift of ``lift_height`` and a hold.  The arm moves through its position
actuators inside the physics, one joint target per step; nothing is teleported or welded.  Everything
in the :class:`~simgrasp.outcome.Outcome` comes from the simulated contacts and poses (the executor's
module doc says how); ``extra["touched_by_hand_or_arm"]`` names the objects a geom other than the
fingers' touched (the hand's housing, an arm link), present only when one did.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from simgrasp import embodiments
from simgrasp import gripper as grip
from simgrasp.camera import CameraModel
from simgrasp.cell import rules
from simgrasp.cell.contacts import ContactTable
from simgrasp.cell.deform import StrainMonitor
from simgrasp.cell.executor import CarrierPath, GraspMotion, check_state, execute_grasp, run_steps
from simgrasp.embodiments import Embodiment
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.motion import GraspPlan, move_steps, path_trajectory, plan_grasp
from simgrasp.objects.material import Material
from simgrasp.objects.mjcf import flex_id, part_vertices
from simgrasp.objects.spec import ObjectSpec
from simgrasp.observation import Observation
from simgrasp.outcome import Outcome
from simgrasp.scene import build_model, hand_prefix, park_position, workspace_of

CAMERA = "rgbd"

#: Why a grasp that passed the checks has no motion plan.
NO_IK = "no IK solution for the pre-grasp, descent or lift"
_MOTION = GraspMotion()


@dataclass
class CellConfig:
    """Motion and evaluation parameters of a trial (the physics is in assets/scene.xml)."""

    # how a grasp moves and closes: simgrasp.cell.executor.GraspMotion (its defaults and their sources)
    pregrasp_height: float = _MOTION.pregrasp_height
    lift_height: float = _MOTION.lift_height
    hold_time: float = _MOTION.hold_time
    approach_speed: float = _MOTION.approach_speed
    lift_speed: float = _MOTION.lift_speed
    joint_speed: float = 1.5  # rad/s peak, free moves (Panda limits: 2.2-2.6 rad/s)
    dwell_time: float = _MOTION.dwell_time
    squeeze_time: float = _MOTION.squeeze_time
    #: ``--close`` (simgrasp.cell.executor.CLOSE_MODES) and libfranka's epsilons (inner, outer) of its window.
    close: str = _MOTION.close
    epsilon: tuple[float, float] = _MOTION.epsilon
    #: Objects held at least this high above the table are taken out of a clutter pile (bench.world).
    success_height: float = rules.SUCCESS_HEIGHT
    grasp_force: float | None = None  # N, F_max of the gripper servo; None: the hand's default_force
    #: The robot (simgrasp.embodiments: an arm carrying a hand), by its --embodiment name.
    embodiment: str = embodiments.DEFAULT
    max_object_speed: float = _MOTION.max_object_speed
    # MuJoCo island sleeping (mjENBL_SLEEP) once a clutter pile has settled (:meth:`Cell.allow_sleep`):
    # objects at rest are not integrated until an awake body (the hand, a falling object) touches
    # them.  Changes outcomes (contact dynamics are chaotic), so off unless a run asks for it
    # (``bench clutter --sleep``, recorded in config.json); benchmarks/bench_sleep.py validates it.
    sleep: bool = False
    #: Leave out of collision checking the robot's body pairs that can never touch at any joint configuration
    #: (:func:`simgrasp.scene.robot_exclusions`, rule in :mod:`simgrasp.reach`): no result changes, the narrow
    #: phase is asked less.  The arm cell only (``bench --contact-exclusions``).  Off by default: it saves no
    #: measurable CPU (benchmarks/speedups/step_profile_exclusions.md: MuJoCo's broad phase already drops those
    #: pairs at the body level).
    contact_exclusions: bool = False
    width: int = 640
    height: int = 480

    def motion(self) -> GraspMotion:
        """The executor's motion parameters of this cell."""
        return GraspMotion.of(self)


@dataclass(frozen=True)
class RobotParts:
    """What carries a cell's hand, by its names in the model: the joints and position servos that move it (in
    the same order), the root body of its tree, the prefix of the hand's names, and its home (joint values)."""

    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    root_body: str
    hand_prefix: str
    home: np.ndarray


def _joint_addresses(m: mujoco.MjModel, bodies: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``table`` (jnt_qposadr or jnt_dofadr) of every joint of ``bodies`` (slide joints: one each)."""
    return np.array(
        [table[j] for b in bodies for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])], int
    )


class Cell:
    """The simulated grasping cell for a fixed set of objects.

    ``objects``: the ObjectSpecs that can appear (all start parked; put them on
    the table with :meth:`reset` or :meth:`set_object_pose`).  Body names are
    the spec names (``_1``, ``_2`` appended to repeats): see :meth:`object_names`.
    ``embodiment``: the robot (default: the one ``config.embodiment`` names); its arm's
    names and kinematics and its hand's names, stroke, servo and speed are all the cell uses of it.
    """

    #: What carries the hand (:data:`simgrasp.embodiments.CARRIERS`): this class, the arm;
    #: :class:`simgrasp.floating_cell.FloatingCell`, the hand alone.
    carrier_name = "arm"

    def __init__(
        self, objects: Sequence[ObjectSpec], config: CellConfig | None = None, embodiment: Embodiment | None = None
    ) -> None:
        self.config = config or CellConfig()
        self.embodiment = embodiment or embodiments.get(self.config.embodiment)
        self.arm, self.hand = self.embodiment.arm, self.embodiment.hand
        hand = self.hand
        self.grasp_force = hand.default_force if self.config.grasp_force is None else float(self.config.grasp_force)
        self.specs = list(objects)
        self.model, names = build_model(self.specs, self.embodiment, self.carrier_name, self.config.contact_exclusions)
        self._names = list(names)
        self._index = {n: i for i, n in enumerate(self._names)}
        m = self.model
        self.data = mujoco.MjData(m)
        self.dt = float(m.opt.timestep)
        self.workspace = workspace_of(m)

        robot = self._robot()
        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in robot.joints])
        self._arm_dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in robot.joints])
        hp = robot.hand_prefix  # the hand's names in the model
        self._finger_qadr = np.array([m.jnt_qposadr[m.joint(hp + j).id] for j in hand.finger_joints])
        self._arm_act = np.array([m.actuator(a).id for a in robot.actuators])
        self._grip_act = m.actuator(hand.actuator).id
        self._tendon = m.tendon(hp + hand.tendon).id
        self._cam = m.camera(CAMERA).id

        self._body = np.array([m.body(n).id for n in self._names], int)
        jid = [m.joint(f"{n}/free").id for n in self._names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jid], int)
        self._dadr = np.array([m.jnt_dofadr[j] for j in jid], int)
        self._local_parts = [[part_vertices(p) for p in o.parts] for o in self.specs]
        self._local_vertices = [np.concatenate(parts) for parts in self._local_parts]
        self._materials = [o.material for o in self.specs]

        #: The root body of what carries the hand (the arm's base, or the floating carrier): its tree is the robot.
        self.robot_root = robot_root = m.body(robot.root_body).id
        self._flex = np.array([flex_id(m, n) for n in self._names], int)
        robot_bodies = [b for b in range(m.nbody) if m.body_rootid[b] == robot_root]
        tables = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and m.geom(g).name.startswith("table")]
        self.contacts = ContactTable(
            m,
            self._body,
            self._flex,
            m.body(hp + hand.finger_bodies[0]).id,
            m.body(hp + hand.finger_bodies[1]).id,
            robot_bodies,
            tables,
        )
        self._obj_geoms = [np.flatnonzero(m.geom_bodyid == b) for b in self._body]
        self._contype0 = m.geom_contype.copy()
        self._conaffinity0 = m.geom_conaffinity.copy()
        self._flex_contype0 = m.flex_contype.copy()
        self._flex_conaffinity0 = m.flex_conaffinity.copy()
        # a deformable's node bodies (children of its body) are parked / placed with it
        self._node_bodies = [
            np.flatnonzero(m.body_parentid == b) if f >= 0 else np.zeros(0, int) for b, f in zip(self._body, self._flex)
        ]
        self._node_qadr = [_joint_addresses(m, nbs, m.jnt_qposadr) for nbs in self._node_bodies]
        self._node_dadr = [_joint_addresses(m, nbs, m.jnt_dofadr) for nbs in self._node_bodies]
        self._pads = (m.site(hp + hand.pad_sites[0]).id, m.site(hp + hand.pad_sites[1]).id)
        grip.set_grasp_force(m, self.grasp_force, hand)

        self.home = robot.home
        self._active = np.zeros(len(self._names), bool)
        self._renderer: mujoco.Renderer | None = None
        # (the plan's inputs, its plan): see _plan
        self._plan_memo: tuple[tuple[bytes, float, bytes, float, float], GraspPlan | None] | None = None
        #: Called after every physics step of :meth:`execute` / :meth:`go_home` when set (e.g. a viewer's sync).
        self.step_callback: Callable[[], None] | None = None
        self.reset()
        mujoco.mj_forward(m, self.data)
        self.strains = StrainMonitor(m, self.data, self._body, self._flex)
        self.T_world_base = np.eye(4)
        self.T_world_base[:3, :3] = self.data.xmat[robot_root].reshape(3, 3)
        self.T_world_base[:3, 3] = self.data.xpos[robot_root]

    def _robot(self) -> RobotParts:
        """The names in the model of what carries the hand: the embodiment's arm."""
        arm = self.arm
        return RobotParts(
            tuple(arm.joints), tuple(arm.actuators), arm.base_body, hand_prefix(self.embodiment), arm.home_q()
        )

    def carrier(self) -> ArmCarrier:
        """The executor's :class:`~simgrasp.cell.executor.Carrier` of this cell: the arm."""
        return ArmCarrier(self)

    # ------------------------------------------------------------------ state
    def object_names(self) -> list[str]:
        return list(self._names)

    def active_objects(self) -> list[str]:
        """Objects currently in the scene (not parked)."""
        return [n for n, a in zip(self._names, self._active) if a]

    def spec(self, name: str) -> ObjectSpec:
        return self.specs[self._idx(name)]

    def _idx(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no object {name!r} in the cell (have {', '.join(self._names)})") from None

    def reset(self, poses: Mapping[str, tuple[Sequence[float], Sequence[float]]] | None = None) -> None:
        """Robot at home with the jaws open, every object parked, then ``poses`` {name: (pos, quat)} applied."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._arm_qadr] = self.home
        d.qpos[self._finger_qadr] = self.hand.max_width / 2
        d.ctrl[self._arm_act] = self.home
        d.ctrl[self._grip_act] = self.hand.max_width
        for i in range(len(self._names)):
            self._park(i)
        for name, (pos, quat) in (poses or {}).items():
            self._place(self._idx(name), pos, quat)
        mujoco.mj_forward(m, d)

    def _park(self, i: int) -> None:
        m, d = self.model, self.data
        a = self._qadr[i]
        d.qpos[a : a + 3] = park_position(i)
        d.qpos[a + 3 : a + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[self._dadr[i] : self._dadr[i] + 6] = 0.0
        g = self._obj_geoms[i]
        m.geom_contype[g] = 0
        m.geom_conaffinity[g] = 0
        m.body_gravcomp[self._body[i]] = 1.0
        self._rest_shape(i, parked=True)
        self._active[i] = False

    def _rest_shape(self, i: int, parked: bool) -> None:
        """A deformable back in its rest shape; parked: no contacts, no gravity on its nodes."""
        if self._flex[i] < 0:
            return
        m, d, f = self.model, self.data, self._flex[i]
        d.qpos[self._node_qadr[i]] = 0.0
        d.qvel[self._node_dadr[i]] = 0.0
        m.flex_contype[f] = 0 if parked else self._flex_contype0[f]
        m.flex_conaffinity[f] = 0 if parked else self._flex_conaffinity0[f]
        m.body_gravcomp[self._node_bodies[i]] = 1.0 if parked else 0.0

    def _place(self, i: int, pos, quat) -> None:
        m, d = self.model, self.data
        pos = np.asarray(pos, float)
        quat = np.asarray(quat, float)
        if pos.shape != (3,) or quat.shape != (4,) or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))):
            raise ValueError(f"pose of {self._names[i]!r} must be finite pos (3,) and quat (4,)")
        a = self._qadr[i]
        d.qpos[a : a + 3] = pos
        d.qpos[a + 3 : a + 7] = quat / np.linalg.norm(quat)
        d.qvel[self._dadr[i] : self._dadr[i] + 6] = 0.0
        g = self._obj_geoms[i]
        m.geom_contype[g] = self._contype0[g]
        m.geom_conaffinity[g] = self._conaffinity0[g]
        m.body_gravcomp[self._body[i]] = 0.0
        self._rest_shape(i, parked=False)
        self._active[i] = True

    def set_object_pose(self, name: str, pos: Sequence[float], quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Put ``name`` at ``pos`` / ``quat`` (w, x, y, z) at rest, in the scene (un-parks it)."""
        self._place(self._idx(name), pos, quat)
        mujoco.mj_forward(self.model, self.data)

    def remove_object(self, name: str) -> None:
        """Take ``name`` out of the scene (clutter clearing): parked, no collisions, no gravity."""
        self._park(self._idx(name))
        mujoco.mj_forward(self.model, self.data)

    def object_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and quaternion (w, x, y, z) of the object's body frame."""
        a = self._qadr[self._idx(name)]
        return self.data.qpos[a : a + 3].copy(), self.data.qpos[a + 3 : a + 7].copy()

    def object_vertices_world(self, name: str) -> np.ndarray:
        """The object's collision-surface points (N, 3) in the world frame, at its current pose."""
        i = self._idx(name)
        b = self._body[i]
        R = self.data.xmat[b].reshape(3, 3)
        return self._local_vertices[i] @ R.T + self.data.xpos[b]

    def object_parts_world(self, name: str) -> list[np.ndarray]:
        """Surface points of each convex collision part (list of (N_i, 3)) in the world frame."""
        i = self._idx(name)
        b = self._body[i]
        R, p = self.data.xmat[b].reshape(3, 3), self.data.xpos[b]
        return [v @ R.T + p for v in self._local_parts[i]]

    def object_com(self, name: str) -> np.ndarray:
        """World position (3,) of the object's centre of mass."""
        return self.data.xipos[self._body[self._idx(name)]].copy()

    def resting_height(self, name: str, quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> float:
        """Body-frame z that puts the object's lowest point on the table for orientation ``quat``."""
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(quat, float) / np.linalg.norm(quat))
        v = self._local_vertices[self._idx(name)] @ R.reshape(3, 3).T
        return self.workspace.table_z - float(v[:, 2].min())

    def bottom_height(self, name: str) -> float:
        """Height of the object's lowest point above the table (m)."""
        return float(self.object_vertices_world(name)[:, 2].min()) - self.workspace.table_z

    def in_workspace(self, name: str) -> bool:
        """Active, centre above the workspace square, and not fallen off the table."""
        i = self._idx(name)
        if not self._active[i]:
            return False
        p = self.data.xpos[self._body[i]]
        return self.workspace.contains(p[:2]) and p[2] > self.workspace.table_z - 0.02

    def snapshot(self) -> mujoco.MjData:
        """A copy of the whole physics state (for trying a grasp and coming back: :meth:`restore`)."""
        return copy.copy(self.data)

    def restore(self, snap: mujoco.MjData) -> None:
        """Put the physics back exactly as it was at :meth:`snapshot` (``mj_copyData``: bit-identical)."""
        mujoco.mj_copyData(self.data, self.model, snap)

    def allow_sleep(self, on: bool = True) -> None:
        """Let resting objects sleep (MuJoCo island sleeping) from now on, or wake everything and stop.

        MuJoCo's rules (4.1: engine_sleep.c, "Sleeping islands" in the programming guide): a tree
        sleeps once its whole contact island stays under ``opt.sleep_tolerance`` for a few steps;
        trees with actuators (the arm) never do; a sleeping island wakes when an awake body
        touches it or its qpos / qvel / applied forces are set (parking and placing objects do).
        Contacts between sleeping bodies are not computed, so the contact monitor sees only the
        awake ones: a sleeping object's resting load is not read.  :meth:`snapshot` /
        :meth:`restore` (``mj_copyData``) keep the sleep state, as MuJoCo requires for an exact
        restore.  Enable only after at least one step (MuJoCo computes static bodies then).
        """
        m = self.model
        bit = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        if on:
            m.opt.enableflags |= bit
        else:
            m.opt.enableflags &= ~bit

    def sleeping_objects(self) -> list[str]:
        """Objects whose tree MuJoCo has put to sleep now."""
        m, d = self.model, self.data
        return [n for n, b in zip(self._names, self._body) if d.tree_asleep[m.body_treeid[b]] >= 0]

    def gripper_width(self) -> float:
        return float(self.data.ten_length[self._tendon])

    def arm_q(self) -> np.ndarray:
        return self.data.qpos[self._arm_qadr].copy()

    def _check_state(self) -> None:
        check_state(ArmCarrier(self), self.config.max_object_speed)

    def settle(self, max_time: float = 2.0, v_tol: float = 0.01) -> bool:
        """Step with the robot holding still until every active object moves slower than ``v_tol`` m/s.

        Checked every 0.25 s of simulated time; returns False if still moving after ``max_time``.
        Raises SimulationError on NaN / instability.
        """
        chunk = max(1, int(round(0.25 / self.dt)))
        for _ in range(max(1, int(np.ceil(max_time / 0.25)))):
            mujoco.mj_step(self.model, self.data, nstep=chunk)
            self._check_state()
            if not self._active.any():
                return True
            v = np.array([self.data.qvel[a : a + 3] for a in self._dadr[self._active]])
            if np.max(np.linalg.norm(v, axis=1)) < v_tol:
                return True
        return False

    # ----------------------------------------------------------------- camera
    def camera(self) -> CameraModel:
        m, d = self.model, self.data
        return CameraModel.from_mujoco(
            m.cam_fovy[self._cam], self.config.width, self.config.height, d.cam_xpos[self._cam], d.cam_xmat[self._cam]
        )

    def observe(self, mask: bool = False) -> Observation:
        """Render RGB, metric depth (and optionally the per-pixel object index) from the ``rgbd`` camera."""
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.config.height, self.config.width)
        r = self._renderer
        r.update_scene(self.data, camera=self._cam)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=self._cam)
        depth = r.render().astype(np.float32, copy=True)
        r.disable_depth_rendering()
        seg = None
        if mask:
            r.enable_segmentation_rendering()
            r.update_scene(self.data, camera=self._cam)
            ids = r.render()
            r.disable_segmentation_rendering()
            geom_ids, types = ids[..., 0], ids[..., 1]
            is_geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (geom_ids >= 0)
            is_flex = (types == int(mujoco.mjtObj.mjOBJ_FLEX)) & (geom_ids >= 0)
            seg = np.full(geom_ids.shape, -1, np.int16)
            seg[is_geom] = self.contacts.geom_obj[geom_ids[is_geom]]
            seg[is_flex] = self.contacts.flex_obj[geom_ids[is_flex]]
        return Observation(rgb=rgb, depth=depth, camera=self.camera(), mask=seg)

    def close(self) -> None:
        """Free the renderer's GL context (also done when the cell is garbage-collected)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    # ------------------------------------------------------------ execution
    def _run(self, n: int, arm=None, grip_cmd=None) -> None:
        """Step ``n`` times, feeding per-step arm targets (n', 7) and gripper commands (n'',)."""
        run_steps(ArmCarrier(self), n, arm, self._arm_act, grip_cmd)

    def jaw_axis(self) -> tuple[np.ndarray, np.ndarray]:
        """The point midway between the finger pads and the unit jaw axis (right -> left pad), world frame."""
        a, b = self.data.site_xpos[self._pads[0]], self.data.site_xpos[self._pads[1]]
        axis = a - b
        return 0.5 * (a + b), axis / max(np.linalg.norm(axis), 1e-9)

    def pad_gap(self) -> float:
        """Distance (m) between the two pads' sites now (the strain monitor's straddle test)."""
        return float(np.linalg.norm(self.data.site_xpos[self._pads[0]] - self.data.site_xpos[self._pads[1]]))

    def _validate(self, grasp: WorldGrasp) -> str | None:
        try:
            p = np.asarray(grasp.position, float).reshape(3)
            yaw, wo, wc = float(grasp.yaw), float(grasp.width_open), float(grasp.width_close)
        except (TypeError, ValueError):
            return "grasp: position must be 3 numbers and yaw / widths numbers"
        if not (np.all(np.isfinite(p)) and np.isfinite(yaw) and np.isfinite(wo) and np.isfinite(wc)):
            return "grasp has NaN or infinite values"
        w_max = self.hand.max_width
        if not (0.0 <= wo <= w_max) or not (0.0 <= wc <= w_max):
            return f"grasp widths must be in [0, {w_max}] m, got open {wo:.4f}, close {wc:.4f}"
        if wc > wo:
            return f"closing width {wc:.4f} m is larger than the opening width {wo:.4f} m"
        if not self.workspace.contains(p[:2]):
            (x0, x1), (y0, y1) = self.workspace.bounds
            return f"grasp at ({p[0]:.3f}, {p[1]:.3f}) is outside the workspace x [{x0:.3f}, {x1:.3f}], y [{y0:.3f}, {y1:.3f}]"
        if p[2] < self.workspace.table_z:
            return f"grasp height {p[2]:.3f} m is below the table top ({self.workspace.table_z:.3f} m)"
        return None

    def check_grasp(self, grasp: WorldGrasp) -> str | None:
        """Why :meth:`execute` would refuse ``grasp`` from the arm's current configuration (its widths,
        the workspace, the table, IK for pre-grasp, descent and lift), or None if it would run it.

        Nothing is stepped, so trying candidates costs no simulated time; the plan is kept for
        :meth:`execute`, which then makes the very same motion.
        """
        err = self._validate(grasp)
        if err:
            return err
        return None if self._plan(grasp) is not None else NO_IK

    def _plan(self, grasp: WorldGrasp) -> GraspPlan | None:
        """``plan_grasp`` from the current arm configuration, memoised on its inputs (deterministic)."""
        cfg = self.config
        p = np.asarray(grasp.position, float).reshape(3)
        q0 = self.arm_q()
        key = (p.tobytes(), float(grasp.yaw), q0.tobytes(), cfg.pregrasp_height, cfg.lift_height)
        if self._plan_memo is None or self._plan_memo[0] != key:
            self._plan_memo = (
                key,
                plan_grasp(
                    p,
                    float(grasp.yaw),
                    q0,
                    self.T_world_base,
                    cfg.pregrasp_height,
                    cfg.lift_height,
                    arm=self.arm,
                    tcp_offset=self.hand.tcp_offset,
                ),
            )
        return self._plan_memo[1]

    def execute(self, grasp: WorldGrasp, target: str | None = None, stop_when_damaged: bool = False) -> Outcome:
        """Run one grasp in the physics and return its outcome (never raises for a bad grasp):
        :func:`simgrasp.cell.executor.execute_grasp` on the arm (:class:`ArmCarrier`).

        ``stop_when_damaged``: end the grasp as soon as closing has damaged an object (the
        outcome is then a failure whatever follows: strain and force peaks only grow), for a
        search that needs only to know whether a grasp succeeds; the outcome says ``stopped``.
        """
        return execute_grasp(self.carrier(), grasp, target, self.config.motion(), stop_when_damaged)

    def go_home(self) -> None:
        """Move the arm back to home through the actuators and open the jaws (e.g. between clutter grasps)."""
        q0 = self.arm_q()
        n = move_steps(q0, self.home, self.dt, self.config.joint_speed)
        g = grip.width_ramp(self.gripper_width(), self.hand.max_width, self.dt, self.hand.closing_speed)
        self._run(
            max(n, len(g)) + int(round(self.config.dwell_time / self.dt)),
            path_trajectory(np.array([q0, self.home]), n),
            g,
        )
        self._check_state()


class ArmCarrier:
    """The cell's arm as the executor's :class:`~simgrasp.cell.executor.Carrier`: the hand moves through
    the arm's seven position servos along the IK plan of :func:`simgrasp.motion.plan_grasp` (transfer
    from the current configuration to the pre-grasp, descent and lift waypoints, quintic in time)."""

    def __init__(self, cell: Cell) -> None:
        self.cell = cell
        self.hand = cell.hand
        self.contacts = cell.contacts
        self.strains = cell.strains
        self.materials: list[Material] = cell._materials
        self.names: list[str] = cell._names
        self.object_bodies = cell._body
        self.object_dofs = cell._dadr
        self.grip_act = cell._grip_act
        self.step_callback: Callable[[], None] | None = cell.step_callback
        self.model = cell.model

    @property
    def data(self) -> mujoco.MjData:
        return self.cell.data

    def active(self) -> np.ndarray:
        return self.cell._active

    def bottom(self, i: int) -> float:
        return self.cell.bottom_height(self.names[i])

    def opening(self) -> float:
        return self.cell.gripper_width()

    def jaw_axis(self) -> tuple[np.ndarray, np.ndarray]:
        return self.cell.jaw_axis()

    def pad_gap(self) -> float:
        return self.cell.pad_gap()

    def path(self, grasp: WorldGrasp, motion: GraspMotion) -> CarrierPath | str:
        cell = self.cell
        err = cell._validate(grasp)
        if err:
            return err
        q0 = cell.arm_q()
        plan = cell._plan(grasp)
        if plan is None:
            return NO_IK
        dt, cfg = cell.dt, cell.config
        n = move_steps(q0, plan.q_pregrasp, dt, cfg.joint_speed)
        return CarrierPath(
            cell._arm_act,
            path_trajectory(np.array([q0, plan.q_pregrasp]), n),
            path_trajectory(plan.descent, int(np.ceil(motion.pregrasp_height / motion.approach_speed / dt))),
            path_trajectory(plan.lift, int(np.ceil(motion.lift_height / motion.lift_speed / dt))),
            extra={"yaw_executed": plan.yaw},
        )
