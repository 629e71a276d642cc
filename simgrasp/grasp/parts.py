"""An object's geometry as the oracle and the record's facts read it: convex hulls and parts cut by a strip.

:class:`Parts` holds an object's convex collision parts in the world frame and cuts them at a height
and by the strip a parallel jaw's pads sweep on the table plane (:meth:`Parts.intervals`): the
geometric oracle (:mod:`simgrasp.policies.oracle`) plans its grasps with it, the record's object
width the jaws met on the executed grasp line (:mod:`simgrasp.bench.facts`) is measured with it and
with the same enclosing rule (:func:`enclose`), and the
YCB-50 build (:mod:`simgrasp.objects.build_ycb50`) screens its objects with the oracle built on it.
:func:`min_width` is the narrowest width of a footprint (rotating calipers).  Pure geometry: no
hand number is read here (the callers pass the strip and the heights).
"""

from __future__ import annotations

import numpy as np


def enclose(lo: np.ndarray, hi: np.ndarray, members: np.ndarray, gap: float) -> tuple[np.ndarray, float, float]:
    """Grow the set of parts a jaw pair encloses: from ``members`` (bool per part, at least one with a
    finite interval), add every part whose interval (``lo``, ``hi``, inf where the part is not cut)
    comes closer than ``gap`` to the enclosed span, until none does: no finger fits between them.
    Returns (members, L, H), the enclosed span along the jaw direction.  The oracle's rule for the
    width W it grasps, and the record's for the width the executed jaws met."""
    members = members.copy()
    active = np.isfinite(lo)
    L, H = float(lo[members].min()), float(hi[members].max())
    changed = True
    while changed:
        changed = False
        for j in np.flatnonzero(active & ~members):
            if lo[j] < H + gap and hi[j] > L - gap:
                members[j] = True
                L, H = min(L, float(lo[j])), max(H, float(hi[j]))
                changed = True
    return members, L, H


def hull_2d(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (H, 2); a degenerate input gives its extreme points."""
    # lazy: scipy.spatial costs ~0.3 s, and the policy registry (loaded by `simgrasp --help`) imports the oracle
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points_xy, float)
    try:
        return pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):
        c = pts.mean(axis=0)
        u = np.linalg.svd(pts - c, full_matrices=False)[2][0] if len(pts) > 1 else np.array([1.0, 0.0])
        s = (pts - c) @ u
        return pts[[int(np.argmin(s)), int(np.argmax(s))]]


def min_width(points_xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Narrowest width of the convex hull of 2-D points: (width, unit direction (2,), centre (2,)).

    Rotating calipers: for a convex polygon the minimum width is attained
    perpendicular to one of its edges.  The centre is the midpoint of the width
    along the direction, and the hull's area centroid across it.
    """
    hull = hull_2d(points_xy)
    if len(hull) < 3:
        d = hull[-1] - hull[0]
        u = d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.array([1.0, 0.0])
        return 0.0, np.array([-u[1], u[0]]), hull.mean(axis=0)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.c_[-edges[:, 1], edges[:, 0]]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    proj = normals @ hull.T  # (edges, vertices)
    widths = proj.max(axis=1) - proj.min(axis=1)
    k = int(np.argmin(widths))
    n = normals[k]
    x, y = hull[:, 0], hull[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2.0
    c = np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)
    mid = 0.5 * (proj[k].max() + proj[k].min())
    return float(widths[k]), n, c + n * (mid - c @ n)


class Parts:
    """An object's convex parts, cut at a height and by a strip on the table plane.

    ``above(z)`` gives the footprints of the parts' portions above z (the 3-D
    hull of each part clipped by the plane, projected) as one edge list, so
    that ``intervals`` can cut all of them by a strip at once.  Footprints are
    cached per cut height.
    """

    def __init__(self, parts_world: list[np.ndarray]) -> None:
        from scipy.spatial import ConvexHull, QhullError  # lazy: see hull_2d

        self.verts: list[np.ndarray] = []
        self.edges: list[np.ndarray] = []
        for v in parts_world:
            try:
                simp = ConvexHull(v).simplices
                e = np.concatenate([simp[:, [0, 1]], simp[:, [1, 2]], simp[:, [2, 0]]])
                e = np.unique(np.sort(e, axis=1), axis=0)
            except (QhullError, ValueError):  # flat part: keep every pair, tiny anyway
                idx = np.arange(len(v))
                e = np.array([(i, j) for i in idx for j in idx if i < j]).reshape(-1, 2)
            self.verts.append(v)
            self.edges.append(e)
        self.top = np.array([v[:, 2].max() for v in parts_world])
        self.bottom = np.array([v[:, 2].min() for v in parts_world])
        self.n = len(parts_world)
        self._cache: dict[float, tuple | None] = {}

    def above(self, z: float) -> tuple | None:
        """The footprints above ``z``: (edge starts, edge ends, part index) or None if no part reaches above it."""
        key = round(float(z), 4)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        p0, p1, pid = [], [], []
        for i, (v, e) in enumerate(zip(self.verts, self.edges)):
            if self.top[i] <= z:
                continue
            pts = [v[v[:, 2] >= z, :2]]
            if self.bottom[i] < z:  # the hull's cross-section at z
                a, b = v[e[:, 0]], v[e[:, 1]]
                cross = (a[:, 2] - z) * (b[:, 2] - z) < 0
                a, b = a[cross], b[cross]
                u = (z - a[:, 2]) / (b[:, 2] - a[:, 2])
                pts.append(a[:, :2] + u[:, None] * (b[:, :2] - a[:, :2]))
            h = hull_2d(np.concatenate(pts))
            p0.append(h)
            p1.append(np.roll(h, -1, axis=0))
            pid.append(np.full(len(h), i))
        hit = (np.concatenate(p0), np.concatenate(p1), np.concatenate(pid)) if p0 else None
        self._cache[key] = hit
        return hit

    def intervals(self, z: float, c: np.ndarray, n: np.ndarray, half: float | None) -> tuple[np.ndarray, np.ndarray]:
        """Per part, the (lo, hi) extent along n of its footprint above z within ``half`` of the
        line (c, n) (the whole footprint if ``half`` is None); inf where none."""
        lo = np.full(self.n, np.inf)
        hi = np.full(self.n, -np.inf)
        fp = self.above(z)
        if fp is None:
            return lo, hi
        p0, p1, pid = fp
        r0, r1 = (p0 - c) @ n, (p1 - c) @ n
        if half is None:
            np.minimum.at(lo, pid, r0)
            np.maximum.at(hi, pid, r0)
            return lo, hi
        t = np.array([-n[1], n[0]])
        s0, s1 = (p0 - c) @ t, (p1 - c) @ t
        ds = s1 - s0
        with np.errstate(divide="ignore", invalid="ignore"):
            ua, ub = (-half - s0) / ds, (half - s0) / ds
        flat = ds == 0
        inside = np.abs(s0) <= half
        umin = np.where(flat, np.where(inside, 0.0, np.inf), np.minimum(ua, ub))
        umax = np.where(flat, np.where(inside, 1.0, -np.inf), np.maximum(ua, ub))
        u0, u1 = np.maximum(umin, 0.0), np.minimum(umax, 1.0)
        ok = u0 <= u1
        dr = r1 - r0
        a, b = r0 + u0 * dr, r0 + u1 * dr
        np.minimum.at(lo, pid[ok], np.minimum(a, b)[ok])
        np.maximum.at(hi, pid[ok], np.maximum(a, b)[ok])
        return lo, hi
