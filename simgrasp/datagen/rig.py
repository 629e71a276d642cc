"""The dataset generator's simulation: the work cell, the objects and a free-floating hand (the embodiment's).

Verifying thousands of candidate grasps with the full arm (IK, 7 joint
servos, motion planning) would cost several times more than the grasp
itself.  The rig keeps everything that decides whether a grasp holds -- the
same table, physics options and camera (``assets/workcell.xml``), the same
hand MJCF with its finger pads, the same gripper servo and force model
(:func:`simgrasp.gripper.add_gripper_actuator`) and the same objects
(:func:`simgrasp.objects.mjcf.add_object`) -- and replaces the arm by four
actuated joints that carry the hand (:func:`simgrasp.scene.add_floating_hand`, the floating cell's too): slides along world x, y, z and a hinge
about the vertical (yaw).  They are stiff position servos, so the hand moves
through the physics (it is pushed back by what it touches, it is never
teleported during contact), with gravity compensation standing in for the
arm holding the hand up.

The joints are arranged so that their coordinates ARE the tool centre point
(x, y, z) and the yaw of the jaw-opening direction (0 = opening along world
x), the quantities of a :class:`simgrasp.grasp.grasp.WorldGrasp`.  When the
rig is idle the hand is parked outside the camera's view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from simgrasp.cell.contacts import ContactTable
from simgrasp.cell.deform import StrainMonitor
from simgrasp.embodiments import HandSpec, default_hand
from simgrasp.objects.mjcf import add_object, flex_id, object_vertices
from simgrasp.objects.spec import ObjectSpec
from simgrasp.scene import HAND_PREFIX, WORKCELL_XML, add_floating_hand, workspace_of
from simgrasp.scene import PARK as SCENE_PARK

CAMERA = "rgbd"
#: Prefix of everything the hand brings into the rig model (the cell's, for a hand mounted on an arm).
PREFIX = HAND_PREFIX
#: TCP pose of the parked hand (the floating cell's: simgrasp.scene.PARK).
PARK = SCENE_PARK


@dataclass
class PlacedObject:
    """An object of the scene at its world pose (``quat`` w, x, y, z)."""

    name: str
    spec: ObjectSpec
    pos: np.ndarray
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))


class Rig:
    """A compiled rig for one scene.  ``objects`` are placed at their given poses.

    Attributes used by :mod:`simgrasp.datagen.verify`: ``model``, ``data``,
    ``carrier_qadr`` (qpos addresses of x, y, z, yaw), ``carrier_act`` (their
    actuator ids), ``gripper_act``, ``finger_qadr``, ``object_bodies``
    (name -> body id), ``hand_geoms`` (geom ids of the hand and fingers),
    ``left_geoms`` / ``right_geoms`` (finger geom ids), ``table_geom``.
    """

    def __init__(
        self,
        objects: Sequence[PlacedObject],
        hand: HandSpec | None = None,
        workcell_xml: Path | str = WORKCELL_XML,
        sleep: bool = False,
    ) -> None:
        #: The hand the rig carries (default: the default embodiment's); its MJCF, names, stroke and servo.
        self.hand = h = hand or default_hand()
        spec = mujoco.MjSpec.from_file(str(workcell_xml))
        add_floating_hand(spec, h)  # the carrier and the hand (the floating cell's too)

        self.objects = list(objects)
        for o in self.objects:
            add_object(spec, o.spec, o.name, pos=o.pos, quat=o.quat)
        self.spec = spec
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.carrier_qadr = np.array([m.joint(f"carrier_{a}").qposadr[0] for a in ("x", "y", "z", "yaw")])
        self.carrier_dadr = np.array([m.joint(f"carrier_{a}").dofadr[0] for a in ("x", "y", "z", "yaw")])
        self.carrier_act = np.array([m.actuator(f"carrier_{a}").id for a in ("x", "y", "z", "yaw")])
        self.gripper_act = m.actuator(h.actuator).id
        self.finger_qadr = np.array([m.joint(PREFIX + j).qposadr[0] for j in h.finger_joints])
        self.finger_dadr = np.array([m.joint(PREFIX + j).dofadr[0] for j in h.finger_joints])
        self.tendon_id = m.tendon(PREFIX + h.tendon).id
        self.tcp_site = m.site(PREFIX + h.tcp_site).id
        self.object_bodies = {o.name: m.body(o.name).id for o in self.objects}
        hand_bodies = {i for i in range(m.nbody) if m.body(i).name.startswith(PREFIX)}
        self.hand_geoms = np.array(
            [
                g
                for g in range(m.ngeom)
                if m.geom_bodyid[g] in hand_bodies and (m.geom_contype[g] or m.geom_conaffinity[g])
            ]
        )
        left = m.body(PREFIX + h.finger_bodies[0]).id
        right = m.body(PREFIX + h.finger_bodies[1]).id
        self.left_geoms = np.array([g for g in self.hand_geoms if m.geom_bodyid[g] == left])
        self.right_geoms = np.array([g for g in self.hand_geoms if m.geom_bodyid[g] == right])
        self._footprint: np.ndarray | None = None  # made on first use: _hand_footprint
        self._local: list[np.ndarray] | None = None  # made on first use: local_vertices
        self._contype0 = m.geom_contype.copy()
        self._conaffinity0 = m.geom_conaffinity.copy()
        self.table_geom = m.geom("table").id
        self.object_index = {o.name: i for i, o in enumerate(self.objects)}
        self.object_flexes = np.array([flex_id(m, o.name) for o in self.objects], int)
        self.contacts = ContactTable(
            m,
            [self.object_bodies[o.name] for o in self.objects],
            self.object_flexes,
            left,
            right,
            hand_bodies,
            [self.table_geom],
        )
        self._flex_contype0 = m.flex_contype.copy()
        self._flex_conaffinity0 = m.flex_conaffinity.copy()
        self.pad_sites = (m.site(PREFIX + h.pad_sites[0]).id, m.site(PREFIX + h.pad_sites[1]).id)

        self.workspace = workspace_of(m)
        self.table_z = self.workspace.table_z
        self.camera_id = m.camera(CAMERA).id
        self._check_opening_axis()
        self.park()
        mujoco.mj_forward(m, self.data)
        # objects stand at their placed poses in their rest shapes: the deformables' reference
        self.strains = StrainMonitor(
            m, self.data, np.array([self.object_bodies[o.name] for o in self.objects]), self.object_flexes
        )
        if sleep and not (self.object_flexes >= 0).any():
            # (kept off when a deformable is present: sleeping is not validated with flex objects)
            # Island sleeping: objects at rest are not integrated until something touches them.
            # In a pile most of the contacts are resting ones, and they dominate the step time.
            m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)

    def _check_opening_axis(self) -> None:
        d = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, d)
        jid = self.model.joint(PREFIX + self.hand.finger_joints[0]).id
        ax = d.xaxis[jid]
        if abs(abs(ax[0]) - 1.0) > 1e-6:
            raise ValueError(f"the hand's fingers must open along its y axis (got world axis {ax} at yaw 0)")

    # -- state -----------------------------------------------------------------------------------
    def set_hand(self, x: float, y: float, z: float, yaw: float, width: float) -> None:
        """Place the hand (TCP x, y, z, yaw) with the fingers at opening ``width``, at rest, servos holding it."""
        d = self.data
        d.qpos[self.carrier_qadr] = (x, y, z, yaw)
        d.qvel[self.carrier_dadr] = 0.0
        d.qpos[self.finger_qadr] = 0.5 * width
        d.qvel[self.finger_dadr] = 0.0
        d.ctrl[self.carrier_act] = (x, y, z, yaw)
        d.ctrl[self.gripper_act] = width

    def park(self) -> None:
        self.set_hand(*PARK, self.hand.max_width)

    def settle(self, max_time: float = 2.0, speed: float = 0.01, check_every: float = 0.1) -> float:
        """Step until every object is slower than ``speed`` m/s (or ``max_time``); returns the simulated time."""
        m, d = self.model, self.data
        n_check = max(1, int(round(check_every / m.opt.timestep)))
        t = 0.0
        dofs = [m.body_dofadr[b] for b in self.object_bodies.values()]
        while t < max_time:
            for _ in range(n_check):
                mujoco.mj_step(m, d)
            t += n_check * m.opt.timestep
            if all(np.linalg.norm(d.qvel[a : a + 3]) < speed for a in dofs):
                break
        return t

    def object_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        b = self.object_bodies[name]
        return self.data.xpos[b].copy(), self.data.xquat[b].copy()

    def get_state(self) -> np.ndarray:
        sig = mujoco.mjtState.mjSTATE_INTEGRATION
        s = np.zeros(mujoco.mj_stateSize(self.model, sig))
        mujoco.mj_getState(self.model, self.data, s, sig)
        return s

    def set_state(self, s: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` into a fresh ``MjData`` (``self.data`` is replaced).

        Which trees sleep, and the kinematics MuJoCo keeps for sleeping bodies,
        are not part of ``mj_getState``; a fresh ``MjData`` starts with every
        body awake, so the restored scene never depends on the trials run
        before it.  Resting objects fall asleep again within a few steps, long
        before the hand arrives (the approach alone takes 0.5 s).
        """
        self.data = mujoco.MjData(self.model)
        mujoco.mj_setState(self.model, self.data, s, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)

    # -- isolating a grasp from far objects ------------------------------------------------------
    def _body_xy_boxes(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World xy bounding box (lo, hi) of every object's collision geoms, at the current state."""
        m, d = self.model, self.data
        out = {}
        for name, b in self.object_bodies.items():
            lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
            for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
                if not (self._contype0[g] or self._conaffinity0[g]):
                    continue
                R = d.geom_xmat[g].reshape(3, 3)
                c = d.geom_xpos[g] + R @ m.geom_aabb[g, :3]
                half = np.abs(R) @ m.geom_aabb[g, 3:]
                lo = np.minimum(lo, (c - half)[:2])
                hi = np.maximum(hi, (c + half)[:2])
            f = self.object_flexes[self.object_index[name]]
            if f >= 0:  # a deformable collides through its flex surface
                v = d.flexvert_xpos[m.flex_vertadr[f] : m.flex_vertadr[f] + m.flex_vertnum[f], :2]
                lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
            out[name] = (lo, hi)
        return out

    def _hand_footprint(self) -> np.ndarray:
        """Half extents (along the opening, across it) of the hand's collision geoms, fully open, about the TCP."""
        if self._footprint is None:
            m = self.model
            d = mujoco.MjData(m)
            d.qpos[self.carrier_qadr] = (0.0, 0.0, 0.5, 0.0)
            d.qpos[self.finger_qadr] = 0.5 * self.hand.max_width
            mujoco.mj_forward(m, d)
            ext = np.zeros(2)
            for g in self.hand_geoms:
                R = d.geom_xmat[g].reshape(3, 3)
                c = d.geom_xpos[g] + R @ m.geom_aabb[g, :3]
                half = np.abs(R) @ m.geom_aabb[g, 3:]
                ext = np.maximum(ext, np.abs(c[:2]) + half[:2])
            self._footprint = ext  # at yaw 0 the jaws open along world x
        return self._footprint

    def neighbourhood(self, xy, yaw: float, margin: float) -> list[str]:
        """Objects a grasp at ``xy`` / ``yaw`` can involve.

        Those whose bounding box comes within ``margin`` of the hand's footprint
        (the rectangle its collision geoms cover from above, fully open), plus
        every object touching one of those, transitively (contacts at the
        current state).  Bounding boxes are conservative: an object kept out
        is truly beyond the hand's reach.
        """
        m, d = self.model, self.data
        p = np.asarray(xy, float)[:2]
        c, s = np.cos(yaw), np.sin(yaw)
        to_hand = np.array([[c, s], [-s, c]])  # world xy -> (along, across)
        reach = self._hand_footprint() + margin
        keep = set()
        for name, (lo, hi) in self._body_xy_boxes().items():
            corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]]) - p
            local = corners @ to_hand.T
            if np.all(local.max(axis=0) >= -reach) and np.all(local.min(axis=0) <= reach):
                keep.add(name)
        body_name = {b: n for n, b in self.object_bodies.items()}
        pairs = set()
        for i in range(d.ncon):
            a = body_name.get(int(m.geom_bodyid[d.contact.geom1[i]]))
            b = body_name.get(int(m.geom_bodyid[d.contact.geom2[i]]))
            if a and b and a != b:
                pairs.add((a, b))
        grew = True
        while grew:
            grew = False
            for a, b in pairs:
                if (a in keep) != (b in keep):
                    keep |= {a, b}
                    grew = True
        return sorted(keep)

    def isolate(self, keep) -> None:
        """Simulate only the objects in ``keep``: the others lose their contacts and float
        (gravity compensated) where they are.  Exact for the kept ones as long as nothing
        reaches the others during the trial -- see :meth:`neighbourhood`.  ``None`` restores all."""
        m = self.model
        keep = set(self.object_bodies) if keep is None else set(keep)
        for name, b in self.object_bodies.items():
            geoms = np.arange(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])
            on = name in keep
            m.geom_contype[geoms] = self._contype0[geoms] if on else 0
            m.geom_conaffinity[geoms] = self._conaffinity0[geoms] if on else 0
            m.body_gravcomp[b] = 0.0 if on else 1.0
            f = self.object_flexes[self.object_index[name]]
            if f >= 0:
                m.flex_contype[f] = self._flex_contype0[f] if on else 0
                m.flex_conaffinity[f] = self._flex_conaffinity0[f] if on else 0
                m.body_gravcomp[np.flatnonzero(m.body_parentid == b)] = 0.0 if on else 1.0

    def local_vertices(self) -> list[np.ndarray]:
        """Every object's collision vertices in its body frame (:func:`simgrasp.objects.mjcf.object_vertices`),
        made on first use and kept: the same for every trial of the rig."""
        if self._local is None:
            self._local = [object_vertices(o.spec) for o in self.objects]
        return self._local

    def jaw_axis(self) -> tuple[np.ndarray, np.ndarray]:
        """The point midway between the finger pads and the unit jaw axis, world frame."""
        a, b = self.data.site_xpos[self.pad_sites[0]], self.data.site_xpos[self.pad_sites[1]]
        axis = a - b
        return 0.5 * (a + b), axis / max(np.linalg.norm(axis), 1e-9)

    def pad_gap(self) -> float:
        """Distance (m) between the two pads' sites now."""
        a, b = self.data.site_xpos[self.pad_sites[0]], self.data.site_xpos[self.pad_sites[1]]
        return float(np.linalg.norm(a - b))

    def opening(self) -> float:
        """Current finger gap (m): the tendon length = sum of both finger joints."""
        return float(self.data.ten_length[self.tendon_id])
