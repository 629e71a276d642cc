"""Build the MuJoCo model of the grasping cell: the embodiment + the work cell + objects + gripper model.

The embodiment's arm MJCF (:class:`~simgrasp.embodiments.spec.ArmSpec` ``mjcf``, which carries its
stock hand) and ``assets/workcell.xml`` are loaded with ``mujoco.MjSpec`` (exactly what
``assets/scene.xml`` includes, for the default embodiment); another hand replaces the stock one at the
arm's mount (:func:`mount_hand`); every object becomes a free body
(:func:`simgrasp.objects.mjcf.add_object`) at its own *parking slot* off the
table; the gripper servo (:mod:`simgrasp.gripper`) is added on the hand's
tendon; keyframes are padded with the objects' parking poses.  The compiled
model is cached by content (object geometry and properties), so repeated
trials on the same objects never recompile: :func:`build_model` hands out a
cheap copy of the cached model, which the caller may modify freely.
"""

from __future__ import annotations

import copy
import hashlib
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

import simgrasp
from simgrasp import embodiments
from simgrasp.embodiments import Embodiment, HandSpec
from simgrasp.gripper import add_gripper_actuator, add_position_servo
from simgrasp.objects.mjcf import add_object
from simgrasp.objects.spec import ObjectSpec
from simgrasp.reach import unreachable_pairs

#: The cell of the default embodiment as one file, for the viewer (the model is built from its parts).
SCENE_XML = simgrasp.ASSETS / "scene.xml"
#: The cell without a robot: table, camera, lights, physics options.
WORKCELL_XML = simgrasp.ASSETS / "workcell.xml"
#: Prefix of every name a hand mounted in place of the arm's stock hand brings into the model (the
#: floating-hand rig uses the same), so that its names never meet the arm's.
HAND_PREFIX = "hand/"
#: Where parked objects wait (m): a row behind the robot, out of the camera's view, 1 m up.
PARK_ORIGIN = np.array([-1.0, -2.0, 1.0])
PARK_SPACING = 0.3
#: The floating hand's carrier (:func:`add_floating_hand`): a body with slides along world x, y, z and a hinge
#: about the vertical, named ``carrier_x`` ... ``carrier_yaw`` (joints and their servos).
CARRIER_BODY = "carrier"
CARRIER_AXES = ("x", "y", "z", "yaw")
#: TCP pose (x, y, z, yaw) of the parked floating hand: beside the table, outside the camera's view and its
#: light's shadow (checked by tests/test_clutter_floating.py: no pixel of the camera shows it).
PARK = (0.5, 0.95, 0.45, 0.0)
#: Servo gains of the carrier joints (x, y, z in N/m, N s/m; yaw in N m/rad, N m s/rad).
#: Stiff enough that a 1 kg object sags the hand by < 0.5 mm, damped near critically
#: for the hand's ~0.8 kg (kv ~ 2 sqrt(kp m)).
SLIDE_KP, SLIDE_KV = 20000.0, 300.0
YAW_KP, YAW_KV = 200.0, 8.0
#: Force / torque limits of the carrier (the Panda's payload is 3 kg; its joints give tens of N).
SLIDE_FORCE, YAW_TORQUE = 200.0, 20.0
_CACHE_SIZE = 8
_CACHE: OrderedDict[str, tuple[object, tuple[str, ...]]] = OrderedDict()
#: The robot's body pairs that can never touch (:func:`simgrasp.reach.unreachable_pairs`), by embodiment digest.
_UNREACHABLE: dict[str, list[tuple[str, str]]] = {}


@dataclass(frozen=True)
class Workspace:
    """The marked square on the table: centre (x, y), half sizes (m), table height z."""

    center: tuple[float, float]
    half: tuple[float, float]
    table_z: float

    def contains(self, xy: Sequence[float] | np.ndarray, margin: float = 0.0) -> bool:
        """True if the point (x, y) is inside the workspace shrunk by ``margin`` on every side."""
        dx = abs(float(xy[0]) - self.center[0])
        dy = abs(float(xy[1]) - self.center[1])
        return dx <= self.half[0] - margin and dy <= self.half[1] - margin

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max))."""
        (cx, cy), (hx, hy) = self.center, self.half
        return (cx - hx, cx + hx), (cy - hy, cy + hy)

    def corners(self) -> np.ndarray:
        """The four corners (4, 3) on the table top."""
        (x0, x1), (y0, y1) = self.bounds
        return np.array(
            [[x0, y0, self.table_z], [x1, y0, self.table_z], [x1, y1, self.table_z], [x0, y1, self.table_z]]
        )


def workspace_of(model) -> Workspace:
    """Read the workspace from the scene's ``workspace`` site (a box whose top is the table plane)."""
    sid = model.site("workspace").id
    pos, size = model.site_pos[sid], model.site_size[sid]
    return Workspace((float(pos[0]), float(pos[1])), (float(size[0]), float(size[1])), float(pos[2]))


def park_position(index: int) -> np.ndarray:
    """The parking slot of the ``index``-th object."""
    return PARK_ORIGIN + np.array([0.0, PARK_SPACING * index, 0.0])


def unique_names(objects: Sequence[ObjectSpec]) -> tuple[str, ...]:
    """Body names for the objects: their own names, suffixed _1, _2 ... when repeated."""
    seen: dict[str, int] = {}
    out = []
    for o in objects:
        n = seen.get(o.name, 0)
        seen[o.name] = n + 1
        out.append(o.name if n == 0 else f"{o.name}_{n}")
    if len(set(out)) != len(out):  # e.g. objects called "a" and "a_1" and "a" again
        out = [f"{n}_{i}" for i, n in enumerate(out)]
    return tuple(out)


def _digest(objects: Sequence[ObjectSpec], emb: Embodiment) -> str:
    h = hashlib.sha1(repr(emb).encode())  # every field: the hand's servo is compiled into the model
    # every MJCF the arm, the hand and the work cell may include (edits during a session invalidate the cache)
    for folder in sorted({emb.arm.mjcf.parent, emb.hand.mjcf.parent, WORKCELL_XML.parent}):
        for f in sorted(folder.rglob("*.xml")):
            h.update(f"{f}:{f.stat().st_mtime_ns}".encode())
    for o in objects:
        h.update(repr((o.name, o.mass, o.friction, o.rgba)).encode())
        for p in o.parts:
            h.update(repr((p.kind, tuple(p.size), tuple(p.pos), tuple(p.quat), p.rgba)).encode())
            if p.vertices is not None:
                h.update(np.ascontiguousarray(p.vertices, dtype=np.float64).tobytes())
        for arr in (o.visual_vertices, o.visual_faces):
            h.update(b"|" if arr is None else np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()


def hand_prefix(emb: Embodiment) -> str:
    """What the names of ``emb``'s hand are prefixed with in its cell model ("" for the arm's stock hand)."""
    return "" if emb.hand.mjcf == emb.arm.stock_hand_mjcf else HAND_PREFIX


def robot_spec(emb: Embodiment) -> mujoco.MjSpec:
    """The arm carrying the embodiment's hand in the work cell (no objects, no gripper actuator).

    The same model ``assets/scene.xml`` describes for the default embodiment: the arm MJCF first, then the
    work cell.  A hand other than the arm's stock one replaces it (:func:`mount_hand`).
    """
    xml = f'<mujoco model="simgrasp scene"><include file="{emb.arm.mjcf}"/><include file="{WORKCELL_XML}"/></mujoco>'
    spec = mujoco.MjSpec.from_string(xml)
    if spec.body(emb.arm.base_body) is None:
        raise ValueError(f"{emb.arm.mjcf}: no body {emb.arm.base_body!r} (is the arm in it?)")
    if hand_prefix(emb):
        mount_hand(spec, emb)
    return spec


def mount_hand(spec: mujoco.MjSpec, emb: Embodiment) -> None:
    """Replace the arm's stock hand in ``spec`` by ``emb.hand`` (its MJCF's root body, names prefixed
    :data:`HAND_PREFIX`).

    Deleting the stock hand's root body takes its tendon, coupling and contact exclusions with it; the
    new hand brings its own.  Its contact with the arm's last link at the mount is excluded (MuJoCo's
    parent-child filter does not cover it through the mount body), and the keyframes get the arm's home
    with the new hand's fingers open.
    """
    arm, hand = emb.arm, emb.hand
    mount = spec.body(arm.mount_body)
    if mount is None:
        raise ValueError(f"{arm.mjcf}: no mount body {arm.mount_body!r}")
    for child in list(mount.bodies):
        spec.delete(child)
    hand_spec = mujoco.MjSpec.from_file(str(hand.mjcf))
    root = hand_spec.body(hand.root_body)
    if root is None:
        raise ValueError(f"{hand.mjcf}: no body {hand.root_body!r}")
    mount.add_frame().attach_body(root, HAND_PREFIX, "")
    exclude = spec.add_exclude()
    exclude.bodyname1, exclude.bodyname2 = arm.last_link, HAND_PREFIX + hand.root_body
    for key in spec.keys:
        if len(key.qpos):
            key.qpos = list(arm.home) + [hand.max_width / 2] * len(hand.finger_joints)


def _hand_rotation() -> np.ndarray:
    """Hand frame in the carrier frame: approach (hand z) straight down, fingers opening along carrier x.

    The hand MJCF opens its fingers along its own y axis (Menagerie convention; the rig checks it).
    """
    return np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _quat_to_mat(q) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float) / np.linalg.norm(q))
    return R.reshape(3, 3)


def _mat_to_quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).ravel())
    return q


def add_floating_hand(spec: mujoco.MjSpec, hand: HandSpec) -> None:
    """Add ``hand`` to ``spec`` on a free-floating carrier, with its gripper servo and the carrier's servos.

    Four actuated joints replace the arm: slides along world x, y, z and a hinge about the vertical
    (:data:`CARRIER_AXES`).  They are stiff position servos, so the hand moves through the physics (pushed
    back by what it touches, never teleported during contact), with gravity compensation standing in for an
    arm holding the hand up.  The joints are arranged so that their coordinates ARE the tool centre point
    (x, y, z) and the yaw of the jaw-opening direction (0 = opening along world x), the quantities of a
    :class:`simgrasp.grasp.grasp.WorldGrasp`.  The hand's names are prefixed :data:`HAND_PREFIX`.
    """
    hand_spec = mujoco.MjSpec.from_file(str(hand.mjcf))
    carrier = spec.worldbody.add_body()
    carrier.name = CARRIER_BODY
    carrier.gravcomp = 1.0
    for axis_name, axis in zip(CARRIER_AXES, ((1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 1))):
        j = carrier.add_joint()
        j.name = f"carrier_{axis_name}"
        j.type = mujoco.mjtJoint.mjJNT_HINGE if axis_name == "yaw" else mujoco.mjtJoint.mjJNT_SLIDE
        j.axis = np.asarray(axis, float)
        j.armature = 0.01
    # A massless carrier is singular; a small mass keeps its inertia positive.
    carrier.mass = 0.01
    carrier.inertia = np.array([1e-5, 1e-5, 1e-5])
    carrier.explicitinertial = True

    hb = hand_spec.body(hand.root_body)
    tcp = hand_spec.site(hand.tcp_site)
    if hb is None or tcp is None:
        raise ValueError(f"{hand.mjcf}: needs a body {hand.root_body!r} and a site {hand.tcp_site!r}")
    # The hand body keeps its own pose in its parent (the Panda flange's -45 deg turn):
    # compose the attachment frame so that hand-frame orientation = R and the TCP
    # (a site of the hand body) lands on the carrier origin.
    R = _hand_rotation()
    R_body = _quat_to_mat(hb.quat)
    tcp_in_parent = np.asarray(hb.pos, float) + R_body @ np.asarray(tcp.pos, float)
    R_frame = R @ R_body.T
    frame = carrier.add_frame()
    frame.pos = -R_frame @ tcp_in_parent
    frame.quat = _mat_to_quat(R_frame)
    frame.attach_body(hb, HAND_PREFIX, "")
    for b in spec.bodies:
        if b.name.startswith(HAND_PREFIX):
            b.gravcomp = 1.0
    add_gripper_actuator(spec, tendon=HAND_PREFIX + hand.tendon, hand=hand)
    for axis_name in CARRIER_AXES:
        kp, kv, lim = (YAW_KP, YAW_KV, YAW_TORQUE) if axis_name == "yaw" else (SLIDE_KP, SLIDE_KV, SLIDE_FORCE)
        add_position_servo(spec, f"carrier_{axis_name}", mujoco.mjtTrn.mjTRN_JOINT, f"carrier_{axis_name}", kp, kv, lim)


def robot_exclusions(emb: Embodiment) -> list[tuple[str, str]]:
    """The body pairs of ``emb``'s arm and hand in the work cell (the world's static geoms included) that can
    never touch at any joint configuration (:func:`simgrasp.reach.unreachable_pairs`; derived once per
    embodiment and process)."""
    key = _digest([], emb)
    if key not in _UNREACHABLE:
        m = robot_spec(emb).compile()
        _UNREACHABLE[key] = unreachable_pairs(m, m.body(emb.arm.base_body).id)
    return list(_UNREACHABLE[key])


def build_spec(
    objects: Sequence[ObjectSpec],
    embodiment: Embodiment | None = None,
    carrier: str = "arm",
    contact_exclusions: bool = False,
):
    """The cell's ``MjSpec``: the embodiment (default: :data:`simgrasp.embodiments.DEFAULT`) in the work
    cell + its gripper actuator + parked objects.  ``carrier`` (:data:`simgrasp.embodiments.CARRIERS`):
    ``arm``, the embodiment's arm carrying its hand; ``floating``, its hand alone on the floating carrier
    (:func:`add_floating_hand`), no arm.  ``contact_exclusions`` (the arm only): the pairs of
    :func:`robot_exclusions` are excluded from collision checking (they cannot touch: no result changes).

    Returns (spec, names) with ``names`` the objects' body names in order.
    """
    emb = embodiment or embodiments.get()
    if carrier == "floating":
        spec = mujoco.MjSpec.from_file(str(WORKCELL_XML))
        add_floating_hand(spec, emb.hand)
    elif carrier == "arm":
        spec = robot_spec(emb)
        for a, b in robot_exclusions(emb) if contact_exclusions else []:
            exclude = spec.add_exclude()
            exclude.bodyname1, exclude.bodyname2 = a, b
    else:
        raise ValueError(f"unknown carrier {carrier!r} (known: {', '.join(embodiments.CARRIERS)})")
    if spec.actuator(emb.hand.actuator) is None:
        add_gripper_actuator(spec, tendon=hand_prefix(emb) + emb.hand.tendon, hand=emb.hand)
    names = unique_names(objects)
    for i, (o, n) in enumerate(zip(objects, names)):
        add_object(spec, o, n, pos=park_position(i))
        # Objects start parked (no gravity); compiling it in also keeps MuJoCo's
        # gravity-compensation pass on, so the cell can toggle it at run time.
        spec.body(n).gravcomp = 1.0
    # Keyframes of the robot alone: pad with the objects' (parked) poses and the gripper ctrl.
    model_nu = None
    for key in spec.keys:
        if len(key.qpos):
            key.qpos = list(key.qpos) + [v for i in range(len(names)) for v in (*park_position(i), 1.0, 0.0, 0.0, 0.0)]
        if len(key.qvel):
            key.qvel = list(key.qvel) + [0.0] * (6 * len(names))
        if len(key.ctrl):
            if model_nu is None:
                model_nu = len(spec.actuators)
            key.ctrl = list(key.ctrl) + [emb.hand.max_width] * (model_nu - len(key.ctrl))
    return spec, names


def build_model(
    objects: Sequence[ObjectSpec],
    embodiment: Embodiment | None = None,
    carrier: str = "arm",
    contact_exclusions: bool = False,
):
    """A fresh copy of the compiled cell model for ``objects``, ``carrier`` and ``contact_exclusions``
    (:func:`build_spec`; cached) and the objects' body names."""
    emb = embodiment or embodiments.get()
    key = f"{carrier}:{int(contact_exclusions)}:{_digest(objects, emb)}"
    hit = _CACHE.get(key)
    if hit is None:
        spec, names = build_spec(objects, emb, carrier, contact_exclusions)
        hit = (spec.compile(), names)
        _CACHE[key] = hit
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    model, names = hit
    return copy.copy(model), names
