"""Force against compression of a deformable object, squeezed by the hand's pads in the cell's physics.

A compression test, run on the floating-hand rig (:mod:`simgrasp.datagen.rig`: the
cell's table, physics options, hand MJCF, pads, contact settings and gripper servo),
for one object standing alone at its rest pose:

1. the hand is placed around the object at a yaw (jaw axis through the object's
   vertical centre line) and a height, open wider than the object there;
2. the jaws close towards zero with a small force cap (:data:`CONTACT_FORCE`),
   so they come to rest on the object;
3. the force cap is raised slowly and geometrically (:data:`RAMP_TIME`) to ``force``: at every
   instant the jaws stall where the object pushes back with the cap, so the
   record is quasi-static force against compression;
4. every :data:`SAMPLE_EVERY` steps: the squeeze (the smaller of the two fingers'
   summed normal forces, :class:`simgrasp.cell.contacts.ContactMonitor`), the
   finger gap and the body's ovalisation (:meth:`simgrasp.cell.deform.FlexNodes.ovalisation_along`).

From the record: the stiffness the pads meet (least-squares slope of force on
compression over the elastic window, :func:`fit`) and the force at which the
ovalisation crosses the card's yield strain.  The card's own prediction is
``k`` and ``F_y = k * yield_strain * W`` (``W`` the body's width under the pads,
:func:`simgrasp.objects.geometry.squeeze_width`): the thin-ring formulas are linear up to first yield.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from simgrasp.cell.contacts import ContactMonitor
from simgrasp.datagen.rig import PREFIX, PlacedObject, Rig
from simgrasp.embodiments import default_hand
from simgrasp.objects.geometry import narrowest_xy, squeeze_width
from simgrasp.objects.material import SQUEEZE_DEPTH
from simgrasp.objects.mjcf import object_vertices
from simgrasp.objects.spec import ObjectSpec

#: Force cap (N) with which the jaws first close onto the object: small against every card's force range.
CONTACT_FORCE = 0.5
#: Time (s) to bring the jaws to the object, then to ramp the force cap up (quasi-static: the
#: slowest squeeze mode of a card, a 10 g cup on 250 N/m, has a period of ~40 ms).
CLOSE_TIME, RAMP_TIME = 0.4, 0.6
SAMPLE_EVERY = 5
#: The pads squeeze this far below the object's top (m): around the cards' squeeze depth
#: (:data:`simgrasp.objects.material.SQUEEZE_DEPTH`), half a pad higher and lower.
DEPTHS = (SQUEEZE_DEPTH - 0.0075, SQUEEZE_DEPTH + 0.0075)
#: Height (m) the fingertips keep above the table on the bench beyond the hand's lowest TCP: at the
#: lowest TCP the squeezed fingertips drag on the table, and the table's friction reads as stiffness.
TABLE_CLEARANCE = 0.003
#: Number of jaw yaws per height.
N_YAWS = 4
#: Clearance (m) per finger the open hand needs around the object at a yaw.
CLEARANCE = 0.002
#: Deformables the flex cannot bring into the +-25 % band at every yaw and height, with the measured
#: reason (experiments/physics/calibration.md); tests/test_calibration.py checks that exactly these
#: are out of the band, so that one drifting out, or one brought in, is seen.  None since the foam
#: brick, the household sponge and the chips tube got flex forms of their own (FORMS in
#: experiments/physics/calibrate.py): with the base pinned they were 0.38-3.26x, 0.25-2.06x and 0.66-1.33x.
OUT_OF_BAND: dict[str, str] = {}
#: The elastic window of the fit: compressions up to this fraction of the width (the thin-ring
#: formulas are small-deflection ones) and forces from this fraction of the window's largest.
MAX_COMPRESSION, MIN_FORCE_SHARE = 0.3, 0.1


@dataclass
class Squeeze:
    """One compression test: the record and what is read from it."""

    yaw_deg: float
    depth: float  # m below the object's top
    width: float  # m: the finger gap at first contact of both pads
    stiffness: float | None  # N/m, the fit's slope (None: too few samples in the window)
    yield_force: float | None  # N: squeeze when the ovalisation crossed the yield strain (None: not crossed)
    peak_force: float
    force: list[float] = field(default_factory=list)  # N, per sample
    compression: list[float] = field(default_factory=list)  # m, per sample
    ovalisation: list[float] = field(default_factory=list)  # per sample

    def summary(self) -> dict:
        d = asdict(self)
        for k in ("force", "compression", "ovalisation"):
            d.pop(k)
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}


def card_yield_force(obj: ObjectSpec, width: float | None = None) -> float | None:
    """The card's first-yield squeeze (N): ``k * yield_strain * W``; None where compression does not damage."""
    m = obj.material
    if not m.deformable or m.yield_strain is None:
        return None
    return float(m.stiffness or 0.0) * float(m.yield_strain) * (squeeze_width(obj) if width is None else width)


def fit(force: np.ndarray, compression: np.ndarray, width: float) -> float | None:
    """Stiffness (N/m): least squares of ``F = k x`` over the elastic window (module doc).

    Through the origin, as the card's linear formula is: a free intercept lets a few
    samples of the ramp's start swing the slope.
    """
    f, x = np.asarray(force, float), np.asarray(compression, float)
    ok = (x > 0) & (x <= MAX_COMPRESSION * width) & (f > 0)
    if ok.sum() < 3:
        return None
    ok &= f >= MIN_FORCE_SHARE * f[ok].max()
    if ok.sum() < 3:
        return None
    return float(np.dot(f[ok], x[ok]) / np.dot(x[ok], x[ok]))


def squeeze(obj: ObjectSpec, yaw: float, depth: float, force: float, stroke: float | None = None) -> Squeeze:
    """One compression test of ``obj`` (module doc) at jaw ``yaw`` (rad, object frame), ``depth`` below its top.

    ``force``: the largest force cap (N); it may exceed the hand's range (a test bench, not a grasp).
    ``stroke``: the largest opening (m); wider than the hand's (its finger joints' range widened) for a
    body the hand cannot open around (065-i, 065-j: 84-88 mm against 80 mm), so that its card can be
    measured with the same pads and contacts all the same.
    """
    if not obj.material.deformable:
        raise ValueError(f"{obj.name} is rigid: nothing to calibrate")
    v = object_vertices(obj)
    rig = Rig([PlacedObject(obj.name, obj, np.array([0.0, 0.0, 0.0]))])
    m, d = rig.model, rig.data
    # stand the object on the table at the workspace's centre
    body = rig.object_bodies[obj.name]
    qadr = m.jnt_qposadr[m.body_jntadr[body]]
    centre_xy = 0.5 * (v.min(axis=0) + v.max(axis=0))[:2]
    xy = np.asarray(rig.workspace.center, float)
    d.qpos[qadr : qadr + 3] = (xy[0] - centre_xy[0], xy[1] - centre_xy[1], rig.table_z - v[:, 2].min() + 1e-4)
    mujoco.mj_forward(m, d)
    rig.settle(max_time=0.5)
    fn = rig.strains.nodes[0]
    flex = int(rig.object_flexes[0])
    top = rig.table_z + float(v[:, 2].max() - v[:, 2].min())
    z = max(rig.table_z + default_hand().min_tcp_height, top - depth)
    pos = d.xpos[body] + d.xmat[body].reshape(3, 3) @ np.array([*centre_xy, 0.0])
    w_open = float(rig.hand.max_width if stroke is None else max(stroke, rig.hand.max_width))
    if w_open > rig.hand.max_width:
        m.jnt_range[[m.joint(PREFIX + j).id for j in rig.hand.finger_joints]] = (0.0, 0.5 * w_open)
        m.tendon_range[rig.tendon_id] = (0.0, w_open)
    rig.set_hand(float(pos[0]), float(pos[1]), z, float(yaw), w_open)
    mujoco.mj_forward(m, d)
    act = rig.gripper_act
    mon = ContactMonitor(rig.contacts)
    dt = m.opt.timestep
    m.actuator_forcerange[act] = (-CONTACT_FORCE, CONTACT_FORCE)
    d.ctrl[act] = 0.0
    width = None
    n_close = int(round(CLOSE_TIME / dt))
    for _ in range(n_close):
        mujoco.mj_step(m, d)
        mon.update(d, collide=False, watch=True)
        if width is None and mon.squeeze[0] > 0:
            width = rig.opening()
    if width is None:
        raise ValueError(f"{obj.name}: the pads did not reach the object at yaw {np.rad2deg(yaw):.0f} deg")
    out = Squeeze(float(np.rad2deg(yaw)), float(depth), float(width), None, None, 0.0)
    n_ramp = int(round(RAMP_TIME / dt))
    yield_strain = obj.material.yield_strain
    for i in range(n_ramp):
        # geometric ramp: as many samples per decade of force for a 250 N/m cup as for a 36 kN/m can
        f = CONTACT_FORCE * (force / CONTACT_FORCE) ** ((i + 1) / n_ramp)
        m.actuator_forcerange[act] = (-f, f)
        mujoco.mj_step(m, d)
        mon.update(d, collide=False, watch=True)
        if i % SAMPLE_EVERY:
            continue
        point, axis = rig.jaw_axis()
        sq = float(mon.squeeze[0])
        ov = fn.ovalisation_along(m, d, flex, point, axis)
        out.force.append(sq)
        out.compression.append(width - rig.opening())
        out.ovalisation.append(ov)
        if out.yield_force is None and yield_strain is not None and ov >= yield_strain:
            out.yield_force = sq
    out.peak_force = float(mon.peak_squeeze[0])
    out.stiffness = fit(np.array(out.force), np.array(out.compression), width)
    return out


def stroke_for(obj: ObjectSpec, max_width: float) -> float:
    """The opening (m) the bench needs around ``obj``: the hand's, or its widest extent plus clearance."""
    v = object_vertices(obj)
    need = float(max(np.ptp(v[:, 0]), np.ptp(v[:, 1]))) + 4 * CLEARANCE
    return max(max_width, need) if squeeze_width(obj) > max_width - 2 * CLEARANCE else max_width


def yaws_for(obj: ObjectSpec, max_width: float, n: int = N_YAWS) -> list[float]:
    """``n`` jaw yaws (rad, object frame) around which the open hand fits the object.

    A round body fits at every yaw: ``n`` yaws over 180 deg from its narrowest
    direction.  A block fits only near its narrow side (a 70 x 110 mm sponge in
    an 80 mm stroke: a few degrees): ``n`` yaws spread over the range that fits.
    """
    v = object_vertices(obj)
    _, normal, _ = narrowest_xy(v)
    base = float(np.arctan2(normal[1], normal[0]))
    offs = np.deg2rad(np.arange(-90.0, 90.0, 1.0))
    fits = np.array(
        [np.ptp(v[:, :2] @ [np.cos(base + o), np.sin(base + o)]) <= max_width - 2 * CLEARANCE for o in offs]
    )
    if fits.all():
        return [base + np.pi * i / n for i in range(n)]
    # the contiguous range around the narrowest direction (offset 0, index 90)
    lo = hi = 90
    while lo > 0 and fits[lo - 1]:
        lo -= 1
    while hi < len(offs) - 1 and fits[hi + 1]:
        hi += 1
    return [base + float(o) for o in np.linspace(offs[lo], offs[hi], n)]


def depths_for(obj: ObjectSpec, min_tcp_height: float, pad_height: float) -> list[float]:
    """The squeeze depths below the object's top (m): :data:`DEPTHS` where the object is tall enough;
    on a low one (a sponge) two depths between the pads' full contact (the pad's centre half a pad
    below the top) and the lowest TCP plus :data:`TABLE_CLEARANCE`; one where that range is empty."""
    v = object_vertices(obj)
    height = float(np.ptp(v[:, 2]))
    deepest = height - min_tcp_height - TABLE_CLEARANCE
    if max(DEPTHS) <= deepest:
        return list(DEPTHS)
    shallow = 0.5 * pad_height
    if deepest <= shallow:
        return [max(0.0, deepest)]
    return [shallow, deepest]


def measure(obj: ObjectSpec, force: float, max_width: float, depths=None) -> list[Squeeze]:
    """Compression tests at every yaw (:func:`yaws_for`) and depth (module doc; :func:`depths_for` by default),
    on a bench of :func:`stroke_for`'s opening."""
    stroke = stroke_for(obj, max_width)
    if depths is None:
        depths = depths_for(obj, default_hand().min_tcp_height, default_hand().pad_height)
    return [squeeze(obj, y, dep, force, stroke) for dep in depths for y in yaws_for(obj, stroke)]
