"""The grasping cell: objects on the table, the camera, and physical grasp execution.

:class:`Cell` owns one MuJoCo model (see :mod:`simgrasp.scene`) and one data.
Objects that are not on the table are *parked*: off the table, collisions and
gravity off, so a pile can be cleared object by object without recompiling.

:meth:`Cell.execute` runs a grasp the way the paper's robot does (sec. 7):
from the current (home) configuration to a pre-grasp ``pregrasp_height``
above the grasp with the jaws opened to w_o, a straight descent, closing
towards w_c, a lift of ``lift_height`` and a hold.  The arm moves through its
position actuators inside the physics, one joint target per step; nothing is
teleported or welded.  Everything in the :class:`~simgrasp.outcome.Outcome`
comes from the simulated contacts and poses:

* contacts are read every physics step (normal forces from the constraint
  solver: with elliptic cones the first row of a contact's efc block is its
  normal force, what ``mj_contactForce`` returns);
* ``collision`` / ``table_contact``: any robot geom touched a non-target
  object / the table from the start of the approach to the end of closing;
* squeeze on an object = min over the two fingers of the summed normal force
  that finger's geoms exert on it (a squeeze needs both jaws);
* damage: the summed normal force between a fragile object and any one other
  body (finger, table, another object) exceeded ``ObjectSpec.fragility``;
  summing per body makes it independent of how many contact points MuJoCo
  uses for one face;
* success: at the end of the hold the target's lowest point is at least
  ``success_height`` above the table, it touches the hand, and it was not
  damaged; ``drop``: it rose at least ``drop_rise`` with the gripper, then
  ended below that height.

With ``target=None`` the target is the object squeezed hardest at the end of
closing (clutter: "whatever the gripper got").
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import mujoco
import numpy as np

from simgrasp import gripper as grip
from simgrasp.camera import CameraModel
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.motion import move_steps, path_trajectory, plan_grasp
from simgrasp.objects.mjcf import part_vertices
from simgrasp.objects.spec import ObjectSpec
from simgrasp.observation import Observation
from simgrasp.outcome import Outcome
from simgrasp.scene import HAND_BODIES, ROBOT_BASE, build_model, park_position, workspace_of

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
ARM_ACTUATORS = tuple(f"actuator{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_joint1", "finger_joint2")
CAMERA = "rgbd"

# Geom kinds for the contact monitor.
_OTHER, _TABLE, _ROBOT, _LEFT, _RIGHT, _OBJECT = 0, 1, 2, 3, 4, 5


@dataclass
class CellConfig:
    """Motion and evaluation parameters of a trial (the physics is in assets/scene.xml)."""

    pregrasp_height: float = 0.05  # paper 7.2: "about 5 cm above the object"
    lift_height: float = 0.15
    hold_time: float = 1.0
    approach_speed: float = 0.10  # m/s, descent
    lift_speed: float = 0.15  # m/s
    joint_speed: float = 1.5  # rad/s peak, free moves (Panda limits: 2.2-2.6 rad/s)
    dwell_time: float = 0.1  # s at pre-grasp and grasp, lets the servos converge
    squeeze_time: float = 0.3  # s after the close command, for the squeeze to build
    success_height: float = 0.10
    drop_rise: float = 0.05
    max_object_speed: float = 20.0  # m/s; faster = unstable simulation
    width: int = 640
    height: int = 480


@dataclass
class _Monitor:
    """Per-trial contact statistics, filled by :meth:`Cell._run`."""

    n_obj: int
    robot_touch: np.ndarray = field(init=False)  # (n_obj,) robot touched object in the collision window
    table_touch: bool = False
    peak_force: np.ndarray = field(init=False)  # (n_obj,) max per-body summed normal force
    peak_squeeze: np.ndarray = field(init=False)  # (n_obj,) max min(left, right)
    squeeze: np.ndarray = field(init=False)  # (n_obj,) current min(left, right)

    def __post_init__(self) -> None:
        self.robot_touch = np.zeros(self.n_obj, bool)
        self.peak_force = np.zeros(self.n_obj)
        self.peak_squeeze = np.zeros(self.n_obj)
        self.squeeze = np.zeros(self.n_obj)


class SimulationError(RuntimeError):
    """NaN or instability in the physics (caught by :meth:`Cell.execute`)."""


class Cell:
    """The simulated grasping cell for a fixed set of objects.

    ``objects``: the ObjectSpecs that can appear (all start parked; put them on
    the table with :meth:`reset` or :meth:`set_object_pose`).  Body names are
    the spec names (``_1``, ``_2`` appended to repeats): see :meth:`object_names`.
    """

    def __init__(self, objects: Sequence[ObjectSpec], config: CellConfig | None = None) -> None:
        self.config = config or CellConfig()
        self.specs = list(objects)
        self.model, names = build_model(self.specs)
        self._names = list(names)
        self._index = {n: i for i, n in enumerate(self._names)}
        m = self.model
        self.data = mujoco.MjData(m)
        self.dt = float(m.opt.timestep)
        self.workspace = workspace_of(m)

        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self._arm_dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        self._finger_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in FINGER_JOINTS])
        self._arm_act = np.array([m.actuator(a).id for a in ARM_ACTUATORS])
        self._grip_act = m.actuator(grip.ACTUATOR).id
        self._tendon = m.tendon(grip.TENDON).id
        self._cam = m.camera(CAMERA).id

        self._body = np.array([m.body(n).id for n in self._names], int)
        jid = [m.joint(f"{n}/free").id for n in self._names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jid], int)
        self._dadr = np.array([m.jnt_dofadr[j] for j in jid], int)
        self._local_parts = [[part_vertices(p) for p in o.parts] for o in self.specs]
        self._local_vertices = [np.concatenate(parts) for parts in self._local_parts]
        self._fragility = np.array([np.inf if o.fragility is None else float(o.fragility) for o in self.specs])
        self._any_fragile = bool(np.isfinite(self._fragility).any())

        # Contact monitor tables: geom -> kind, geom -> object index.
        robot_root = m.body(ROBOT_BASE).id
        left, right = m.body("left_finger").id, m.body("right_finger").id
        self._hand_bodies = {m.body(b).id for b in HAND_BODIES}
        kind = np.full(m.ngeom, _OTHER, np.int8)
        obj = np.full(m.ngeom, -1, np.int32)
        body_obj = {b: i for i, b in enumerate(self._body)}
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b in body_obj:
                kind[g], obj[g] = _OBJECT, body_obj[b]
            elif b == left:
                kind[g] = _LEFT
            elif b == right:
                kind[g] = _RIGHT
            elif m.body_rootid[b] == robot_root:
                kind[g] = _ROBOT
            elif b == 0 and m.geom(g).name.startswith("table"):
                kind[g] = _TABLE
        self._geom_kind, self._geom_obj = kind, obj
        self._is_robot = (kind >= _ROBOT) & (kind <= _RIGHT)
        self._is_table = kind == _TABLE
        self._geom_body = m.geom_bodyid.copy()
        self._obj_geoms = [np.flatnonzero(obj == i) for i in range(len(self._names))]
        self._contype0 = m.geom_contype.copy()
        self._conaffinity0 = m.geom_conaffinity.copy()
        self._elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._force6 = np.zeros(6)

        from simgrasp.robot import HOME

        self.home = np.asarray(HOME, float).copy()
        self._active = np.zeros(len(self._names), bool)
        self._renderer = None
        #: Called after every physics step of :meth:`execute` / :meth:`go_home` when set (e.g. a viewer's sync).
        self.step_callback = None
        self.reset()
        mujoco.mj_forward(m, self.data)
        self.T_world_base = np.eye(4)
        self.T_world_base[:3, :3] = self.data.xmat[robot_root].reshape(3, 3)
        self.T_world_base[:3, 3] = self.data.xpos[robot_root]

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
        d.qpos[self._finger_qadr] = grip.MAX_WIDTH / 2
        d.ctrl[self._arm_act] = self.home
        d.ctrl[self._grip_act] = grip.MAX_WIDTH
        for i in range(len(self._names)):
            self._park(i)
        for name, (pos, quat) in (poses or {}).items():
            self._place(self._idx(name), pos, quat)
        mujoco.mj_forward(m, d)

    def _park(self, i: int) -> None:
        m, d = self.model, self.data
        a = self._qadr[i]
        d.qpos[a:a + 3] = park_position(i)
        d.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[self._dadr[i]:self._dadr[i] + 6] = 0.0
        g = self._obj_geoms[i]
        m.geom_contype[g] = 0
        m.geom_conaffinity[g] = 0
        m.body_gravcomp[self._body[i]] = 1.0
        self._active[i] = False

    def _place(self, i: int, pos, quat) -> None:
        m, d = self.model, self.data
        pos = np.asarray(pos, float)
        quat = np.asarray(quat, float)
        if pos.shape != (3,) or quat.shape != (4,) or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))):
            raise ValueError(f"pose of {self._names[i]!r} must be finite pos (3,) and quat (4,)")
        a = self._qadr[i]
        d.qpos[a:a + 3] = pos
        d.qpos[a + 3:a + 7] = quat / np.linalg.norm(quat)
        d.qvel[self._dadr[i]:self._dadr[i] + 6] = 0.0
        g = self._obj_geoms[i]
        m.geom_contype[g] = self._contype0[g]
        m.geom_conaffinity[g] = self._conaffinity0[g]
        m.body_gravcomp[self._body[i]] = 0.0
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
        return self.data.qpos[a:a + 3].copy(), self.data.qpos[a + 3:a + 7].copy()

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

    def gripper_width(self) -> float:
        return float(self.data.ten_length[self._tendon])

    def arm_q(self) -> np.ndarray:
        return self.data.qpos[self._arm_qadr].copy()

    def _check_state(self) -> None:
        d = self.data
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number or not np.all(np.isfinite(d.qpos)):
            raise SimulationError(f"simulation unstable at t={d.time:.3f} s (NaN or bad acceleration)")
        if self._active.any():
            v = np.array([d.qvel[a:a + 3] for a in self._dadr[self._active]])
            if np.max(np.linalg.norm(v, axis=1)) > self.config.max_object_speed:
                raise SimulationError(f"simulation unstable at t={d.time:.3f} s (object faster than "
                                      f"{self.config.max_object_speed} m/s)")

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
            v = np.array([self.data.qvel[a:a + 3] for a in self._dadr[self._active]])
            if np.max(np.linalg.norm(v, axis=1)) < v_tol:
                return True
        return False

    # ----------------------------------------------------------------- camera
    def camera(self) -> CameraModel:
        m, d = self.model, self.data
        return CameraModel.from_mujoco(m.cam_fovy[self._cam], self.config.width, self.config.height,
                                       d.cam_xpos[self._cam], d.cam_xmat[self._cam])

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
            seg = np.full(geom_ids.shape, -1, np.int16)
            seg[is_geom] = self._geom_obj[geom_ids[is_geom]]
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
    def _run(self, n: int, arm=None, grip_cmd=None, mon: _Monitor | None = None,
             collide: bool = False, watch: bool = False) -> None:
        """Step ``n`` times, feeding per-step arm targets (n', 7) and gripper commands (n'',).

        Targets shorter than ``n`` hold their last value.  ``collide``: record robot
        contacts with objects / the table.  ``watch``: record contact forces.
        """
        m, d = self.model, self.data
        ctrl = d.ctrl
        arm_act, grip_act = self._arm_act, self._grip_act
        na = 0 if arm is None else len(arm)
        ng = 0 if grip_cmd is None else len(grip_cmd)
        cb = self.step_callback
        contacts = self._contacts
        for i in range(n):
            if i < na:
                ctrl[arm_act] = arm[i]
            if i < ng:
                ctrl[grip_act] = grip_cmd[i]
            mujoco.mj_step(m, d)
            if cb is not None:
                cb()
            if mon is not None:
                contacts(mon, collide, watch)

    def _contacts(self, mon: _Monitor, collide: bool, watch: bool) -> None:
        """Fold this step's contacts into ``mon`` (the hot path: a few vectorised numpy calls)."""
        d = self.data
        if d.ncon == 0:
            mon.squeeze[:] = 0.0
            return
        con = d.contact
        g = con.geom
        rob = self._is_robot[g]
        if not rob.any() and not self._any_fragile:
            mon.squeeze[:] = 0.0  # forces only matter where the robot is or something can break
            return
        obj = self._geom_obj[g]
        if collide:
            other = g[:, ::-1]
            touch = rob & (obj[:, ::-1] >= 0)
            if touch.any():
                mon.robot_touch[obj[:, ::-1][touch]] = True
            if not mon.table_touch:
                mon.table_touch = bool((rob & self._is_table[other]).any())
        if not watch:
            return
        o = obj.ravel()
        sel = o >= 0
        if not sel.any():
            mon.squeeze[:] = 0.0
            return
        if self._elliptic:
            adr = con.efc_address
            fn = np.where(adr >= 0, d.efc_force[np.maximum(adr, 0)], 0.0)
        else:
            fn = np.zeros(d.ncon)
            for c in np.flatnonzero(sel.reshape(-1, 2).any(axis=1)):
                mujoco.mj_contactForce(self.model, d, int(c), self._force6)
                fn[c] = self._force6[0]
        # both sides of every contact as (object, other geom, normal force) rows
        og = g[:, ::-1].ravel()[sel]
        o = o[sel]
        f = np.repeat(fn, 2)[sel]
        nobj, nbody = len(self._names), self.model.nbody
        # summed per (object, other body): independent of MuJoCo's number of contact points
        tot = np.bincount(o * nbody + self._geom_body[og], weights=f, minlength=nobj * nbody)
        np.maximum(mon.peak_force, tot.reshape(nobj, nbody).max(axis=1), out=mon.peak_force)
        ok = self._geom_kind[og]
        left = np.bincount(o, weights=f * (ok == _LEFT), minlength=nobj)
        right = np.bincount(o, weights=f * (ok == _RIGHT), minlength=nobj)
        np.minimum(left, right, out=mon.squeeze)
        np.maximum(mon.peak_squeeze, mon.squeeze, out=mon.peak_squeeze)

    def _validate(self, grasp: WorldGrasp) -> str | None:
        try:
            p = np.asarray(grasp.position, float).reshape(3)
            yaw, wo, wc = float(grasp.yaw), float(grasp.width_open), float(grasp.width_close)
        except (TypeError, ValueError):
            return "grasp: position must be 3 numbers and yaw / widths numbers"
        if not (np.all(np.isfinite(p)) and np.isfinite(yaw) and np.isfinite(wo) and np.isfinite(wc)):
            return "grasp has NaN or infinite values"
        if not (0.0 <= wo <= grip.MAX_WIDTH) or not (0.0 <= wc <= grip.MAX_WIDTH):
            return f"grasp widths must be in [0, {grip.MAX_WIDTH}] m, got open {wo:.4f}, close {wc:.4f}"
        if wc > wo:
            return f"closing width {wc:.4f} m is larger than the opening width {wo:.4f} m"
        if not self.workspace.contains(p[:2]):
            (x0, x1), (y0, y1) = self.workspace.bounds
            return f"grasp at ({p[0]:.3f}, {p[1]:.3f}) is outside the workspace x [{x0:.3f}, {x1:.3f}], y [{y0:.3f}, {y1:.3f}]"
        if p[2] < self.workspace.table_z:
            return f"grasp height {p[2]:.3f} m is below the table top ({self.workspace.table_z:.3f} m)"
        return None

    def execute(self, grasp: WorldGrasp, target: str | None = None) -> Outcome:
        """Run one grasp in the physics and return its outcome (never raises for a bad grasp)."""
        t0 = time.perf_counter()
        sim0 = self.data.time
        out = Outcome(target=target)
        try:
            self._execute(grasp, target, out)
        except (SimulationError, mujoco.FatalError) as exc:
            out.sim_error, out.success, out.error = True, False, str(exc)
        except (KeyError, ValueError) as exc:
            out.error = f"{type(exc).__name__}: {exc}"
            out.ik_failure = True
        out.sim_time = float(self.data.time - sim0)
        out.wall_time = time.perf_counter() - t0
        return out

    def _execute(self, grasp: WorldGrasp, target: str | None, out: Outcome) -> None:
        cfg, dt = self.config, self.dt
        if target is not None:
            self._idx(target)
        err = self._validate(grasp)
        if err:
            out.ik_failure, out.error = True, err
            return
        p = np.asarray(grasp.position, float).reshape(3)
        wo, wc = float(grasp.width_open), float(grasp.width_close)
        q0 = self.arm_q()
        plan = plan_grasp(p, float(grasp.yaw), q0, self.T_world_base, cfg.pregrasp_height, cfg.lift_height)
        if plan is None:
            out.ik_failure, out.error = True, "no IK solution for the pre-grasp, descent or lift"
            return
        out.extra["yaw_executed"] = plan.yaw
        mon = _Monitor(len(self._names))
        dwell = int(round(cfg.dwell_time / dt))

        # 1. transfer to the pre-grasp while opening to w_o; wait for the jaws.
        n = move_steps(q0, plan.q_pregrasp, dt, cfg.joint_speed)
        arm = path_trajectory(np.array([q0, plan.q_pregrasp]), n)
        g_open = grip.width_ramp(self.gripper_width(), wo, dt)
        self._run(max(n, len(g_open)) + dwell, arm, g_open, mon, collide=True, watch=True)
        self._check_state()
        # 2. straight descent.
        n = int(np.ceil(cfg.pregrasp_height / cfg.approach_speed / dt))
        self._run(n + dwell, path_trajectory(plan.descent, n), None, mon, collide=True, watch=True)
        self._check_state()
        # 3. close towards w_c at the hand's speed, let the squeeze build.
        g_close = grip.width_ramp(wo, wc, dt)
        self._run(len(g_close) + int(round(cfg.squeeze_time / dt)), None, g_close, mon, collide=True, watch=True)
        self._check_state()
        squeeze_at_close = mon.squeeze.copy()
        if target is None:
            target = self._names[int(np.argmax(squeeze_at_close))] if squeeze_at_close.max() > 0 else None
            out.target = target
        ti = None if target is None else self._idx(target)
        z_start = None if ti is None else self.bottom_height(target)
        # 4. lift and 5. hold, tracking the target's height.
        n = int(np.ceil(cfg.lift_height / cfg.lift_speed / dt))
        lift = path_trajectory(plan.lift, n)
        max_rise = 0.0
        chunk = max(1, int(round(0.05 / dt)))
        total = n + int(round(cfg.hold_time / dt))
        for s in range(0, total, chunk):
            k = min(chunk, total - s)
            self._run(k, lift[s:s + k] if s < n else None, None, mon, watch=True)
            if ti is not None:
                max_rise = max(max_rise, self.bottom_height(target) - z_start)
        self._check_state()

        out.final_width = self.gripper_width()
        others = np.ones(len(self._names), bool)
        if ti is not None:
            others[ti] = False
        out.collision = bool((mon.robot_touch & others).any())
        out.table_contact = mon.table_touch
        damaged = mon.peak_force > self._fragility
        out.damage = bool(damaged.any())
        out.extra["damaged"] = [self._names[i] for i in np.flatnonzero(damaged)]
        out.extra["touched"] = [self._names[i] for i in np.flatnonzero(mon.robot_touch)]
        out.extra["squeeze_at_close"] = float(squeeze_at_close[ti]) if ti is not None else 0.0
        if ti is not None:
            out.peak_squeeze_force = float(mon.peak_squeeze[ti])
            out.extra["peak_contact_force"] = float(mon.peak_force[ti])
            height = self.bottom_height(target)
            out.lift_height = float(height - z_start)
            # up there AND touching the hand: an object that merely sits high in a pile is not held
            held = height >= cfg.success_height and ti in self._touching_robot()
            out.success = bool(held and not damaged[ti])
            out.drop = bool(not held and max_rise >= cfg.drop_rise)
            out.extra["max_rise"] = float(max_rise)

    def _touching_robot(self) -> set[int]:
        """Indices of the objects in contact with the robot now."""
        d = self.data
        if d.ncon == 0:
            return set()
        g = d.contact.geom
        rob = self._is_robot[g]
        obj = self._geom_obj[g][:, ::-1]
        return set(obj[rob & (obj >= 0)].tolist())

    def go_home(self) -> None:
        """Move the arm back to home through the actuators and open the jaws (e.g. between clutter grasps)."""
        q0 = self.arm_q()
        n = move_steps(q0, self.home, self.dt, self.config.joint_speed)
        g = grip.width_ramp(self.gripper_width(), grip.MAX_WIDTH, self.dt)
        self._run(max(n, len(g)) + int(round(self.config.dwell_time / self.dt)),
                  path_trajectory(np.array([q0, self.home]), n), g)
        self._check_state()
