"""Oracle grasps: computed from an object's known pose and geometry, for ANY ObjectSpec.

Used to validate the cell before any network exists and as the upper-bound
baseline.  Only the object's convex collision parts in the world frame are
used (their surface points), so primitives, decomposed household objects and
imported meshes are all handled the same way.

A top-down parallel-jaw grasp is a line on the table (centre c, jaw direction
n) and a height z.  For a candidate line the parts are cut by the strip the
pads sweep when they close (``strip_half`` either side of the line, on the
table plane); each cut part gives an interval along n and its top / bottom
heights.  Parts whose top is below the fingertips (``fingertip_below_tcp``
under the TCP) are passed over.  Starting from the part on the line, the
jaws must enclose every interval closer than a finger's thickness plus
clearance (no room for a finger between them); the enclosed span is the
object width W there.  The grasp is feasible if W fits in the hand with at
least ``min_clearance`` per side and both open fingers land in free space.
Then w_o = W + 2 * clearance (less if the hand or a neighbouring part leaves
less room); the closing width is the protocol's (``Policy.plan``: w_c = mu * w_o,
paper 7.1), the proposal's ``width_close`` is w_o.  The TCP goes ``grasp_depth`` below
the top of the enclosed parts (half their height for flat objects), never
lower than ``min_tcp_height`` above the table.

The geometry (cutting parts by the strip, the footprint's narrowest width) is
:mod:`simgrasp.grasp.parts`, public: the record's facts measure with it too.

Candidate lines: the narrowest width of the whole footprint (rotating
calipers on its 2-D convex hull) and of every part, and lines across the
footprint's principal axis at and beside the centre of mass (handles, tools).
The feasible candidate closest to the centre of mass wins (least torque when
lifting), the narrower one on ties.  Cup and bowl walls, handles and the
necks of bottles come out of the same rule.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from simgrasp.embodiments import HandSpec, default_hand
from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.grasp.parts import Parts, enclose, min_width
from simgrasp.grasp.world import GRASP_DEPTH, tcp_depth


def _hand_geometry(hand: HandSpec) -> dict[str, float]:
    """The oracle's geometry for ``hand``: its numbers, with margins (see :class:`OracleConfig`)."""
    return {
        "min_tcp_height": hand.min_tcp_height,
        "strip_half": round(hand.pad_length / 2 + 0.0025, 6),
        "finger_thickness": round(hand.finger_thickness + 0.001, 6),
        "fingertip_below_tcp": hand.fingertip_below_tcp,
        "max_width": hand.max_width,
    }


#: The geometry of OracleConfig(): the default embodiment's hand; OracleConfig.for_hand(hand) for any other.
_DEFAULT = _hand_geometry(default_hand())


@dataclass(frozen=True)
class OracleConfig:
    # Clearance per side between an open jaw and the object: ``clearance``, but at most
    # ``clearance_ratio`` x the width so that w_c = mu w_o still squeezes thin objects
    # (w_o = 1.5 W at most: w_c < W for any mu < 0.67), and at least ``min_clearance``;
    # less room than that (hand stroke, neighbouring parts) = not graspable there.
    clearance: float = 0.01
    clearance_ratio: float = 0.25
    min_clearance: float = 0.002
    grasp_depth: float = GRASP_DEPTH  # m below the top of the grasped parts (simgrasp.grasp.world: one rule)
    # The hand's numbers (HandSpec; :meth:`for_hand`), here the default embodiment's (the Franka Hand).
    min_tcp_height: float = _DEFAULT["min_tcp_height"]  # m above the table
    # With margins: the strip the pads sweep is the pads' half length (8.5 mm) plus 2.5 mm, a
    # finger 1 mm thicker than its 21 mm; rounded to the micrometre so that the values are exactly
    # those the committed results were computed with.
    strip_half: float = _DEFAULT["strip_half"]
    finger_thickness: float = _DEFAULT["finger_thickness"]
    fingertip_below_tcp: float = _DEFAULT["fingertip_below_tcp"]
    max_width: float = _DEFAULT["max_width"]  # the hand's stroke: the widest opening a grasp may ask
    # Largest allowed shortfall (m) of the span under the pads against the full extent of
    # the grasped parts along the jaw direction (see _evaluate).
    max_chord_loss: float = 0.004

    @classmethod
    def for_hand(cls, hand: HandSpec, **settings: float) -> OracleConfig:
        """The oracle's geometry for ``hand`` (its pads, fingers, stroke; the margins above), then ``settings``."""
        return cls(**{**_hand_geometry(hand), **settings})


def _evaluate(parts: Parts, c: np.ndarray, n: np.ndarray, table_z: float, cfg: OracleConfig) -> list:
    """Feasible grasps on line (c, n), one per part the line crosses taken as the one to grasp:
    a list of (centre (2,), z, width, clearance)."""
    lo, hi = parts.intervals(-np.inf, c, n, cfg.strip_half)
    dist = np.where(np.isfinite(lo), np.maximum(np.maximum(lo, -hi), 0.0), np.inf)
    out = []
    tops = set()
    for seed in np.flatnonzero(dist <= cfg.strip_half):
        if round(parts.top[seed], 4) in tops:  # same height, same grasp
            continue
        tops.add(round(parts.top[seed], 4))
        r = _evaluate_seed(parts, c, n, int(seed), table_z, cfg)
        if r is not None:
            out.append(r)
    return out


def _evaluate_seed(parts: Parts, c: np.ndarray, n: np.ndarray, seed: int, table_z: float, cfg: OracleConfig):
    top, bottom = parts.top[seed], parts.bottom[seed]
    for _ in range(2):  # the enclosed parts set the height, the height sets which parts count
        z = max(top - tcp_depth(top, bottom, cfg.grasp_depth), table_z + cfg.min_tcp_height)
        z_tip = z - cfg.fingertip_below_tcp
        lo, hi = parts.intervals(z_tip, c, n, cfg.strip_half)
        active = np.isfinite(lo)
        if not active[seed]:
            return None
        seeded = np.zeros(parts.n, bool)
        seeded[seed] = True
        # grow the enclosed span while the next part leaves no room for a finger
        members, L, H = enclose(lo, hi, seeded, cfg.finger_thickness + 2.0 * cfg.min_clearance)
        top, bottom = parts.top[members].max(), parts.bottom[members].min()
    width = H - L
    # The pads must meet surfaces facing each other: the span cut by the pads' strip must be
    # the whole extent of the enclosed parts along n (an off-centre chord of a round object
    # would squeeze it out sideways).
    flo, fhi = parts.intervals(z_tip, c, n, None)
    if (fhi[members].max() - flo[members].min()) - width > cfg.max_chord_loss:
        return None
    # room for the open fingers: the hand's stroke and the nearest parts left and right
    others = active & ~members
    left, right = others & (hi <= L), others & (lo >= H)
    gap_l = L - hi[left].max() if left.any() else np.inf
    gap_r = lo[right].min() - H if right.any() else np.inf
    wanted = max(cfg.min_clearance, min(cfg.clearance, cfg.clearance_ratio * width))
    room = min(wanted, 0.5 * (cfg.max_width - width), gap_l - cfg.finger_thickness, gap_r - cfg.finger_thickness)
    if room < cfg.min_clearance:
        return None
    return c + n * 0.5 * (L + H), float(z), float(width), float(room)


def _candidates(parts_world: list[np.ndarray], com_xy: np.ndarray):
    pts = np.concatenate(parts_world)[:, :2]
    out = []
    _, n, c = min_width(pts)
    out.append((c, n))
    for v in parts_world:
        _, n, c = min_width(v[:, :2])
        out.append((c, n))
    d = pts - pts.mean(axis=0)
    a = np.linalg.svd(d, full_matrices=False)[2][0]
    across = np.array([-a[1], a[0]])
    for s in (0.0, -0.015, 0.015, -0.03, 0.03, -0.05, 0.05):
        out.append((com_xy + s * a, a))  # jaws close along the principal axis...
        out.append((com_xy + s * a, across))  # ...and across it
    return out


def grasps_from_parts(
    parts_world: list[np.ndarray], table_z: float, com: np.ndarray | None = None, config: OracleConfig = OracleConfig()
) -> list[WorldGrasp]:
    """Feasible top-down grasps on an object given its parts' world points, best first."""
    parts_world = [np.asarray(v, float) for v in parts_world]
    com_xy = np.asarray(com, float)[:2] if com is not None else np.concatenate(parts_world)[:, :2].mean(axis=0)
    parts = Parts(parts_world)
    scored = []
    found = []
    for c, n in _candidates(parts_world, com_xy):
        n = np.asarray(n, float)
        found += [(r, n) for r in _evaluate(parts, np.asarray(c, float), n, table_z, config)]
    for (centre, z, width, room), n in found:
        score = float(np.linalg.norm(centre - com_xy)) + 0.1 * width
        yaw = float(np.arctan2(n[1], n[0]))
        yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2  # jaw symmetry: [-pi/2, pi/2)
        w_o = min(width + 2.0 * room, config.max_width)
        scored.append(
            (score, WorldGrasp(np.array([centre[0], centre[1], z]), yaw, w_o, w_o, quality=1.0 / (1.0 + 10.0 * score)))
        )
    scored.sort(key=lambda t: t[0])
    return [g for _, g in scored]


def grasp_from_points(
    points_world: np.ndarray, table_z: float, config: OracleConfig = OracleConfig()
) -> WorldGrasp | None:
    """Best grasp on a convex object given its world-frame surface points (N, 3); None if none fits."""
    found = grasps_from_parts([np.asarray(points_world, float)], table_z, None, config)
    return found[0] if found else None


def oracle_grasps(cell, target: str | None = None, config: OracleConfig | None = None) -> list[tuple[str, WorldGrasp]]:
    """(object name, best grasp) for ``target``, or for every graspable object in the workspace.

    ``config``: default, the geometry of the cell's hand (:meth:`OracleConfig.for_hand`).

    Without a target the objects are ordered top of the pile first (highest
    top surface), the natural order for clearing clutter from above; the
    grasps' ``quality`` follows that order (1 for the first, decreasing), so a
    caller that sorts by quality keeps it.
    """
    if config is None:
        config = OracleConfig.for_hand(cell.hand)
    names = [target] if target is not None else [n for n in cell.active_objects() if cell.in_workspace(n)]
    table_z = cell.workspace.table_z
    found = []
    for name in names:
        parts = cell.object_parts_world(name)
        gs = grasps_from_parts(parts, table_z, cell.object_com(name), config)
        if gs:
            found.append((max(float(v[:, 2].max()) for v in parts), name, gs[0]))
    found.sort(key=lambda t: -t[0])
    k = max(len(found), 1)
    return [(name, replace(g, quality=1.0 - 0.5 * i / k)) for i, (_, name, g) in enumerate(found)]
