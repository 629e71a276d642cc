"""Facts about the grasped object that a record keeps besides the outcome: its pose, its extent across
the executed grasp line and the width the executed jaws met, from the cell's ground truth at the
moment of the observation, measured with the oracle's own geometry (:class:`simgrasp.grasp.parts.Parts`,
with :class:`simgrasp.policies.oracle.OracleConfig`'s strip, fingertips and finger).

Both cut the object's collision parts above the fingertips (TCP height minus the hand's
``fingertip_below_tcp``) by the strip the pads sweep (``strip_half`` either side of the grasp line):

- ``object_width``: the whole extent of the cut parts along the jaw direction (None where the line
  misses the object there): how big the object is across this line;
- ``enclosed_width``: the width the jaws met, the oracle's W for this line and opening: the cut parts
  between the open pads (overlapping the executed opening w_o about the grasp centre), grown by the
  oracle's enclosing rule (:func:`simgrasp.grasp.parts.enclose`: a part closer than a finger's
  thickness plus clearance leaves no room for a finger, so the jaws enclose it too); None where
  nothing lies between the pads.  On a bowl's or a cup's rim it is the wall, where ``object_width``
  is the whole bowl; across a mug's hollow with the pads on its walls it is the whole mug.  It is the
  wall as the collision parts model it: a scan's convex decomposition makes a thin curved wall a few
  convex parts wider than the skin (ycb50's bowl: 25 to 38 mm across at the rim grasps of
  single-edinet-ycb50), and the physics collides with those parts, not with the skin.  Records
  from before 2026-12-21 lack it (their classes are "width not recorded":
  :mod:`simgrasp.bench.failures`).

With them beside the policy's raw w_o, a width error can be told from a bad position.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.grasp.parts import Parts, enclose
from simgrasp.policies.oracle import OracleConfig

if TYPE_CHECKING:
    from simgrasp.simulation import Cell


def snapshot(cell: Cell, names: list[str]) -> dict[str, dict]:
    """Pose and world collision parts of ``names``, taken before the grasp moves anything."""
    out = {}
    for n in names:
        pos, quat = cell.object_pose(n)
        out[n] = {
            "pos": [float(v) for v in pos],
            "quat": [float(v) for v in quat],
            "parts": [np.asarray(v, float) for v in cell.object_parts_world(n)],
        }
    return out


def _cut(parts: list[np.ndarray], grasp: WorldGrasp) -> tuple[np.ndarray, np.ndarray]:
    """Per part, (lo, hi) along the jaw direction at the fingertips' height within the pads' strip."""
    cfg = OracleConfig()
    p = np.asarray(grasp.position, float)
    n = np.array([np.cos(grasp.yaw), np.sin(grasp.yaw)])
    return Parts(parts).intervals(float(p[2]) - cfg.fingertip_below_tcp, p[:2], n, cfg.strip_half)


def _extent(parts: list[np.ndarray], grasp: WorldGrasp) -> tuple[float, float] | None:
    """(lo, hi) of the parts along the jaw line at the fingertips' height, or None."""
    return _span(*_cut(parts, grasp))


def _span(lo: np.ndarray, hi: np.ndarray) -> tuple[float, float] | None:
    """(lo, hi) over the cut parts, or None where none is cut."""
    ok = np.isfinite(lo)
    if not ok.any():
        return None
    return float(lo[ok].min()), float(hi[ok].max())


def enclosed_width(parts: list[np.ndarray], grasp: WorldGrasp) -> float | None:
    """The width the jaws of ``grasp`` met (m): see the module docstring; None where nothing lies between them."""
    return _enclosed(*_cut(parts, grasp), grasp)


def _enclosed(lo: np.ndarray, hi: np.ndarray, grasp: WorldGrasp) -> float | None:
    cfg = OracleConfig()
    half = 0.5 * float(grasp.width_open)
    between = np.isfinite(lo) & (lo < half) & (hi > -half)
    if not between.any():
        return None
    _, lo_span, hi_span = enclose(lo, hi, between, cfg.finger_thickness + 2.0 * cfg.min_clearance)
    return hi_span - lo_span


def aimed_at(snap: dict[str, dict], grasp: WorldGrasp) -> str | None:
    """The object the grasp line is closest to (0 when it crosses the centre), among the snapshot's."""
    best, name = np.inf, None
    for n, s in snap.items():
        e = _extent(s["parts"], grasp)
        if e is None:
            continue
        d = max(e[0], -e[1], 0.0)
        if d < best:
            best, name = d, n
    return name


def object_facts(snap: dict[str, dict], name: str | None, grasp: WorldGrasp) -> dict:
    """``object_pose``, ``object_width`` and ``enclosed_width`` (m) of ``name`` for the record (None for no object)."""
    if name is None or name not in snap:
        return {"object_pose": None, "object_width": None, "enclosed_width": None}
    s = snap[name]
    lo, hi = _cut(s["parts"], grasp)  # once: both widths read the same cut (a hull per part)
    e = _span(lo, hi)
    return {
        "object_pose": {"pos": s["pos"], "quat": s["quat"]},
        "object_width": None if e is None else e[1] - e[0],
        "enclosed_width": _enclosed(lo, hi, grasp),
    }
