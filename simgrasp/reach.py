"""Contact pairs of a robot that cannot touch at any joint configuration: derived from its geometry and joint limits.

MuJoCo's collision pipeline sends every pair of geoms whose bounding boxes overlap to the narrow phase, also
pairs that can never meet (the arm's shoulder and the table, two links two joints apart).  An excluded
pair (``<contact><exclude>``) is never tested; when its geoms never come within the contact margin of
each other it would never have made a contact, so excluding it changes no bit of a simulation
(``tests/test_speedups_s15.py`` runs trials both ways and compares them byte for byte).

The rule (:func:`unreachable_pairs`), for each pair of bodies (A, B) of the robot's tree, or the world's
static geoms (the table, its legs, the floor) and a robot body:

1. only pairs MuJoCo would test: not both fixed to the world, not parent and child (MuJoCo's parent
   filter, on weld bodies), not already excluded, and at least one geom pair whose contype / conaffinity
   collide;
2. the relative pose of A and B depends only on the joints on the kinematic path between them; pairs
   with more than :data:`MAX_JOINTS` of them are left alone (the rule cannot bound them cheaply);
3. over the box of those joints' limits (widened by :data:`LIMIT_SLACK`: MuJoCo's limits are soft), the
   smallest distance between the pair's geoms is bounded from below by branch and bound: at a box's
   centre MuJoCo's own ``mj_geomDistance`` gives the distance d, and no configuration in the box is
   closer than ``d - sum_k h_k L_k`` (``h_k`` the box's half width along joint k, ``L_k`` how fast a
   point of the moving body can move per radian of joint k: its largest distance from the joint's
   axis, bounded by the lengths of the chain, or 1 for a slide joint);
4. the pair is excluded when every box is proved farther apart than :data:`CLEARANCE` plus the pair's
   contact margin.  A box whose centre is that close, or one that would need splitting below
   :data:`MIN_HALF_WIDTH`, keeps the pair.

Objects are free bodies (a lifted one goes wherever the hand takes it): no pair with an object is
excluded.

What it saves in the benchmark's cell: nothing measurable (``benchmarks/speedups/step_profile_exclusions.md``,
1.00x): MuJoCo's broad phase already drops these pairs by their bodies' bounding boxes, so they seldom reach
the narrow phase at all.  The cell therefore uses them only when asked (``bench --contact-exclusions``).
"""

from __future__ import annotations

import mujoco
import numpy as np

#: Joints on a pair's path above which it is left alone (each one more multiplies the boxes to check).
MAX_JOINTS = 2
#: How far (rad, or m for a slide) a joint is assumed to pass its limit (soft limits, a pushed arm).
LIMIT_SLACK = 0.05
#: Distance (m) beyond the contact margin that a pair must keep at every configuration to be excluded.
CLEARANCE = 0.005
#: The finest box half width (rad) the search splits down to before it gives up on a pair.
MIN_HALF_WIDTH = 1e-3
#: Distances beyond this (m) are all the same to the rule (``mj_geomDistance``'s distmax).
DIST_MAX = 1.0


def _chain(m: mujoco.MjModel, b: int) -> list[int]:
    """``b`` and its ancestors up to the world (body 0), bottom first."""
    out = [b]
    while out[-1] != 0:
        out.append(int(m.body_parentid[out[-1]]))
    return out


def _path_joints(m: mujoco.MjModel, a: int, b: int) -> tuple[list[int], list[int]] | None:
    """The joints between ``a`` and their common ancestor, and between ``b`` and it (None: a free or ball one)."""
    ca, cb = _chain(m, a), _chain(m, b)
    common = next(x for x in ca if x in cb)
    sides = []
    for chain in (ca, cb):
        joints = []
        for body in chain[: chain.index(common)]:
            for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]):
                if int(m.jnt_type[j]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                    return None
                joints.append(int(j))
        sides.append(joints)
    return sides[0], sides[1]


def _reach(m: mujoco.MjModel, joint: int, body: int, geoms: list[int]) -> float:
    """How far (m per rad) a point of ``geoms`` (of ``body``) can move per unit of ``joint``: 1 for a slide;
    for a hinge, a bound on their largest distance from its axis at any configuration (the anchor's
    offset, every body offset down the chain, and the farthest geom's centre plus its bounding radius)."""
    if int(m.jnt_type[joint]) == int(mujoco.mjtJoint.mjJNT_SLIDE):
        return 1.0
    top = int(m.jnt_bodyid[joint])
    length = float(np.linalg.norm(m.jnt_pos[joint]))
    for x in _chain(m, body):
        if x == top:
            break
        length += float(np.linalg.norm(m.body_pos[x]))
    return length + max(float(np.linalg.norm(m.geom_pos[g])) + float(m.geom_rbound[g]) for g in geoms)


def _colliding_geoms(m: mujoco.MjModel, a: int, b: int) -> list[tuple[int, int]]:
    ga = np.flatnonzero(m.geom_bodyid == a)
    gb = np.flatnonzero(m.geom_bodyid == b)
    return [
        (int(x), int(y))
        for x in ga
        for y in gb
        if (m.geom_contype[x] & m.geom_conaffinity[y]) or (m.geom_contype[y] & m.geom_conaffinity[x])
    ]


def _tested(m: mujoco.MjModel, a: int, b: int) -> bool:
    """Whether MuJoCo's broad phase would pass bodies ``a`` and ``b`` on to the narrow phase at all."""
    wa, wb = int(m.body_weldid[a]), int(m.body_weldid[b])
    if wa == 0 and wb == 0:  # both fixed to the world
        return False
    if wa == wb:
        return False
    if not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT):
        pa, pb = int(m.body_weldid[m.body_parentid[wa]]), int(m.body_weldid[m.body_parentid[wb]])
        if (wa == pb or wb == pa) and wa != 0 and wb != 0:
            return False
    sig = (min(a, b) << 16) + max(a, b)
    return not np.any(m.exclude_signature == sig)


def clear_at_every_configuration(m: mujoco.MjModel, a: int, b: int) -> bool:
    """Whether bodies ``a`` and ``b`` of ``m`` stay :data:`CLEARANCE` beyond their contact margin apart at every
    configuration of the joints between them (steps 2-4 of the module's rule)."""
    joints = _path_joints(m, a, b)
    pairs = _colliding_geoms(m, a, b)
    if joints is None or not pairs:
        return False
    ja, jb = joints
    js = ja + jb
    if not js or len(js) > MAX_JOINTS:
        return False
    ga, gb = sorted({p[0] for p in pairs}), sorted({p[1] for p in pairs})
    rate = np.array([_reach(m, j, a, ga) for j in ja] + [_reach(m, j, b, gb) for j in jb])
    lo = np.array([m.jnt_range[j][0] if m.jnt_limited[j] else -np.pi for j in js]) - LIMIT_SLACK
    hi = np.array([m.jnt_range[j][1] if m.jnt_limited[j] else np.pi for j in js]) + LIMIT_SLACK
    need = CLEARANCE + max(max(float(m.geom_margin[x]), float(m.geom_margin[y])) for x, y in pairs)
    qadr = [int(m.jnt_qposadr[j]) for j in js]
    d = mujoco.MjData(m)
    boxes = [((lo + hi) / 2, (hi - lo) / 2)]
    while boxes:
        centre, half = boxes.pop()
        d.qpos[:] = m.qpos0
        d.qpos[qadr] = centre
        mujoco.mj_kinematics(m, d)
        dist = min(mujoco.mj_geomDistance(m, d, x, y, DIST_MAX, None) for x, y in pairs)
        if dist <= need:
            return False  # they come that close at this configuration
        if dist - float(half @ rate) > need:
            continue  # no configuration in this box comes closer
        k = int(np.argmax(half * rate))
        if half[k] / 2 < MIN_HALF_WIDTH:
            return False
        half = half.copy()
        half[k] /= 2
        for s in (-1.0, 1.0):
            c = centre.copy()
            c[k] += s * half[k]
            boxes.append((c, half))
    return True


def unreachable_pairs(m: mujoco.MjModel, root: int) -> list[tuple[str, str]]:
    """The body pairs (names) of the robot whose tree starts at body ``root`` of ``m``, and of the world's static
    geoms and the robot, that the module's rule proves can never touch."""
    robot = [b for b in range(1, m.nbody) if m.body_rootid[b] == root]
    candidates = [(0, b) for b in robot] + [(a, b) for i, a in enumerate(robot) for b in robot[i + 1 :]]
    out = []
    for a, b in candidates:
        if _tested(m, a, b) and clear_at_every_configuration(m, a, b):
            out.append((m.body(a).name, m.body(b).name))
    return out
