"""Geometry helpers that build convex :class:`Part`s and meshes with numpy/trimesh.

Shared by household50 (built once by ``build_household``), the procedural
generator and the importer.  Everything is in metres, object frame, z up.

* :func:`revolve_parts` turns a solid of revolution r(z) into convex parts
  *exactly* (up to the polygonal ring): a solid of revolution is convex over a
  z-range where r(z) is concave, so the profile is cut where its slope turns
  upward and each run becomes one hull -- no decomposition needed.
* :func:`revolve_shell` / :func:`tube` make watertight meshes of concave
  shapes (cups, bowls, handles, a banana) for CoACD.
* :func:`recentre` moves an object so its collision bounding box is centred
  on the origin, the convention of the cell's primitives.

scipy, trimesh and :mod:`~simgrasp.objects.mjcf` (MuJoCo) are imported in the functions that use them:
the importer imports this module and is loaded by ``simgrasp --help``, and together they cost about a second.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import cast

import numpy as np

from simgrasp.objects.spec import ObjectSpec, Part

RGBA = tuple[float, float, float, float]

#: Polygon resolution of revolved parts: 24 sides leave the hull within
#: r * (1 - cos(pi/24)) = 0.9 % of the radius of the true surface.
N_SIDES = 24


def ring(r: float, z: float, n: int = N_SIDES, phase: float = 0.0) -> np.ndarray:
    """``n`` points of a horizontal circle of radius ``r`` at height ``z`` (one point if r == 0)."""
    if r <= 1e-9:
        return np.array([[0.0, 0.0, z]])
    a = phase + np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.c_[r * np.cos(a), r * np.sin(a), np.full(n, z)]


def _concave_runs(profile: np.ndarray, tol: float = 1e-9) -> list[tuple[int, int]]:
    """Index ranges [i, j] (inclusive) of the profile over which r(z) is concave."""
    runs, start = [], 0
    slopes = np.diff(profile[:, 0]) / np.maximum(np.diff(profile[:, 1]), 1e-12)
    for k in range(1, len(slopes)):
        if slopes[k] > slopes[k - 1] + tol:  # slope turns upward: the solid stops being convex
            runs.append((start, k))
            start = k
    runs.append((start, len(profile) - 1))
    return runs


def revolve_parts(profile: Sequence[Sequence[float]], rgba: RGBA | None = None, n: int = N_SIDES) -> list[Part]:
    """Convex mesh parts of the solid obtained by revolving ``profile`` about z.

    ``profile``: (r, z) points with strictly increasing z (bottom to top).
    """
    p = np.asarray(profile, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or np.any(np.diff(p[:, 1]) <= 0):
        raise ValueError("profile must be (r, z) points with strictly increasing z")
    parts = []
    for i, j in _concave_runs(p):
        verts = np.concatenate([ring(r, z, n) for r, z in p[i : j + 1]])
        parts.append(Part("mesh", vertices=verts, rgba=rgba))
    return parts


def hull_part(points: np.ndarray, rgba: RGBA | None = None) -> Part:
    """One convex mesh part: the hull vertices of ``points``."""
    from scipy.spatial import ConvexHull  # lazy: module doc

    pts = np.asarray(points, float)
    return Part("mesh", vertices=pts[ConvexHull(pts).vertices], rgba=rgba)


def ellipsoid_points(radii: Sequence[float], centre: Sequence[float] = (0, 0, 0), subdiv: int = 2) -> np.ndarray:
    """Vertices of an icosphere scaled to an ellipsoid (162 points at subdiv 2)."""
    import trimesh  # lazy: module doc

    v = trimesh.creation.icosphere(subdivisions=subdiv).vertices
    return v * np.asarray(radii, float) + np.asarray(centre, float)


def prism_points(polygon: np.ndarray, z0: float, z1: float) -> np.ndarray:
    """Vertices of a vertical prism over a 2D polygon (M, 2) between heights z0 and z1."""
    poly = np.asarray(polygon, float)
    return np.concatenate([np.c_[poly, np.full(len(poly), z0)], np.c_[poly, np.full(len(poly), z1)]])


def stadium(length: float, width: float, n: int = 12) -> np.ndarray:
    """2D outline of a stadium (rectangle with round ends), centred, long axis x."""
    r = width / 2.0
    c = max(length / 2.0 - r, 0.0)
    a = np.linspace(-np.pi / 2, np.pi / 2, n)
    right = np.c_[c + r * np.cos(a), r * np.sin(a)]
    return np.concatenate([right, -right])


def rounded_rect(lx: float, ly: float, r: float, n: int = 6) -> np.ndarray:
    """2D outline of an lx x ly rectangle with corner radius r, centred."""
    pts = []
    for sx, sy, a0 in ((1, 1, 0.0), (-1, 1, np.pi / 2), (-1, -1, np.pi), (1, -1, 1.5 * np.pi)):
        a = a0 + np.linspace(0.0, np.pi / 2, n)
        pts.append(np.c_[sx * (lx / 2 - r) + r * np.cos(a), sy * (ly / 2 - r) + r * np.sin(a)])
    return np.concatenate(pts)


def revolve_shell(profile: Sequence[Sequence[float]], sections: int = 32):
    """Watertight trimesh of a closed (r, z) polygon revolved about z (a cup, a bowl, a ring)."""
    import trimesh  # lazy: module doc

    p = np.asarray(profile, float)
    if not np.allclose(p[0], p[-1]):
        p = np.vstack([p, p[:1]])
    mesh = trimesh.creation.revolve(p, sections=sections)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def tube(path: np.ndarray, radii: np.ndarray | float, n: int = 16):
    """Watertight trimesh of a circular tube along a 3D polyline, capped at both ends.

    ``radii`` per path point (or one value).  The section frame is parallel
    transported along the path so the tube does not twist.
    """
    import trimesh  # lazy: module doc

    path = np.asarray(path, float)
    m = len(path)
    radii = np.broadcast_to(np.asarray(radii, float), (m,))
    t = np.gradient(path, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0]) if abs(t[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(t[0], ref)
    u /= np.linalg.norm(u)
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rings: list[np.ndarray] = []
    for k in range(m):
        if k:
            u = u - t[k] * (u @ t[k])
            u /= np.linalg.norm(u)
        w = np.cross(t[k], u)
        rings.append(path[k] + radii[k] * (np.outer(np.cos(a), u) + np.outer(np.sin(a), w)))
    verts = np.concatenate(rings + [path[:1], path[-1:]])
    faces = []
    for k in range(m - 1):
        for i in range(n):
            a0, a1 = k * n + i, k * n + (i + 1) % n
            b0, b1 = a0 + n, a1 + n
            faces += [[a0, a1, b1], [a0, b1, b0]]
    c0, c1 = m * n, m * n + 1
    for i in range(n):
        faces.append([c0, (i + 1) % n, i])
        faces.append([c1, (m - 1) * n + i, (m - 1) * n + (i + 1) % n])
    mesh = trimesh.Trimesh(verts, np.array(faces), process=True)
    trimesh.repair.fix_normals(mesh)
    return mesh


def capsule_between(p0: Sequence[float], p1: Sequence[float], radius: float, rgba: RGBA | None = None) -> Part:
    """A capsule part of ``radius`` whose axis runs from ``p0`` to ``p1`` (MJCF's ``fromto``, as a Part)."""
    a, b = np.asarray(p0, float), np.asarray(p1, float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length <= 1e-9 or radius <= 0:
        raise ValueError("a capsule needs two distinct end points and a positive radius")
    z = d / length
    # The shortest rotation taking e_z onto z: q ~ (1 + e_z . z, e_z x z), normalised (no scipy call: tools
    # and rings are chains of dozens of capsules).
    if z[2] < -1.0 + 1e-12:
        quat = (0.0, 1.0, 0.0, 0.0)  # half a turn about x
    else:
        q = np.array([1.0 + z[2], -z[1], z[0], 0.0])
        q /= np.linalg.norm(q)
        quat = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
    c = (a + b) / 2.0
    pos = cast(tuple[float, float, float], tuple(float(v) for v in c))
    return Part("capsule", size=(float(radius), length / 2.0), pos=pos, quat=quat, rgba=rgba)


def capsule_chain(points: np.ndarray, radius: float, closed: bool = False, rgba: RGBA | None = None) -> list[Part]:
    """Capsules of ``radius`` along a polyline (a loop when ``closed``): a round bar bent through ``points``,
    each segment one convex part, the joints filled by the capsules' round ends."""
    pts = np.asarray(points, float)
    ends = list(zip(pts[:-1], pts[1:])) + ([(pts[-1], pts[0])] if closed else [])
    return [capsule_between(a, b, radius, rgba) for a, b in ends]


def rotation(axis: str, angle: float) -> np.ndarray:
    """3x3 rotation about a coordinate axis ('x', 'y' or 'z')."""
    c, s = np.cos(angle), np.sin(angle)
    return {
        "x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def mat_to_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """Rotation matrix -> unit quaternion (w, x, y, z)."""
    from scipy.spatial.transform import Rotation  # lazy: module doc

    x, y, z, w = Rotation.from_matrix(np.asarray(R, float)).as_quat()
    return (float(w), float(x), float(y), float(z))


def quat_to_mat(q: Sequence[float] | np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation  # lazy: module doc

    w, x, y, z = q
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def transform_part(part: Part, R: np.ndarray, t: Sequence[float] = (0.0, 0.0, 0.0)) -> Part:
    """``part`` moved by x -> R x + t."""
    R = np.asarray(R, float)
    tv = np.asarray(t, float)
    if part.kind == "mesh":
        return replace(part, vertices=np.asarray(part.vertices, float) @ R.T + tv)
    pos = R @ np.asarray(part.pos, float) + tv
    quat = mat_to_quat(R @ quat_to_mat(part.quat))
    return replace(part, pos=cast(tuple[float, float, float], tuple(float(x) for x in pos)), quat=quat)


def transform_object(obj: ObjectSpec, R: np.ndarray, t: Sequence[float] = (0.0, 0.0, 0.0)) -> ObjectSpec:
    """``obj`` with all parts and its visual mesh moved by x -> R x + t."""
    R = np.asarray(R, float)
    vis = obj.visual_vertices
    if vis is not None:
        vis = np.asarray(vis, float) @ R.T + np.asarray(t, float)
    return replace(obj, parts=[transform_part(p, R, t) for p in obj.parts], visual_vertices=vis)


def bounds(obj: ObjectSpec) -> np.ndarray:
    """(2, 3) axis-aligned bounds of the collision parts in the object frame."""
    from simgrasp.objects.mjcf import object_vertices  # lazy: module doc

    v = object_vertices(obj)
    return np.stack([v.min(axis=0), v.max(axis=0)])


def recentre(obj: ObjectSpec) -> ObjectSpec:
    """``obj`` translated so its collision bounding box is centred on the origin."""
    b = bounds(obj)
    return transform_object(obj, np.eye(3), -(b[0] + b[1]) / 2.0)


def min_width_xy(points: np.ndarray) -> float:
    """Narrowest width of the points' footprint over all horizontal directions (rotating calipers)."""
    return narrowest_xy(points)[0]


def pad_surface(obj: ObjectSpec) -> np.ndarray:
    """The points the pads meet: the visual mesh where there is one (the flex is made of it), else the hull."""
    from simgrasp.objects.mjcf import object_vertices  # lazy: module doc

    return np.asarray(obj.visual_vertices, float) if obj.visual_vertices is not None else object_vertices(obj)


def pad_mesh(obj: ObjectSpec) -> tuple[np.ndarray, np.ndarray]:
    """The surface the pads meet as (vertices (N, 3), triangles (M, 3)): the visual mesh, else the parts' hull."""
    if obj.visual_vertices is not None and obj.visual_faces is not None:
        return np.asarray(obj.visual_vertices, float), np.asarray(obj.visual_faces, int)
    from scipy.spatial import ConvexHull  # lazy: module doc

    from simgrasp.objects.mjcf import object_vertices  # lazy: module doc

    v = object_vertices(obj)
    return v, ConvexHull(v).simplices


def squeeze_width(obj: ObjectSpec) -> float:
    """The body's narrowest width (m) under the pads: the pad-high band :data:`SQUEEZE_DEPTH` below the top."""
    return body_width_under_pads(*pad_mesh(obj))


def body_width_under_pads(vertices: np.ndarray, faces: np.ndarray) -> float:
    """:func:`squeeze_width` of a surface (vertices, triangles): its width in the pads' band below its top."""
    from simgrasp.embodiments import default_hand
    from simgrasp.objects.material import SQUEEZE_DEPTH

    v = np.asarray(vertices, float)
    return band_width(v, float(v[:, 2].max()) - SQUEEZE_DEPTH, 0.5 * default_hand().pad_height, faces=faces)


def band_width(points: np.ndarray, z: float, half: float, faces: np.ndarray | None = None) -> float:
    """Narrowest horizontal width (m) of the surface within ``half`` of height ``z``.

    The points within the band; where fewer than 3 lie in it (a coarse mesh whose long
    faces span the band: a procedural cup's wall, a tube's side) and ``faces`` are given,
    also the points where the triangles' edges cross the band's two planes (the surface's
    own sections there); all the points where that still gives too few.
    """
    p = np.asarray(points, float)
    band = p[np.abs(p[:, 2] - z) <= half]
    if len(band) < 3 and faces is not None:
        band = np.concatenate([band, plane_crossings(p, faces, z - half), plane_crossings(p, faces, z + half)])
    return narrowest_xy(band if len(band) >= 3 else p)[0]


def plane_crossings(vertices: np.ndarray, faces: np.ndarray, z: float) -> np.ndarray:
    """Points (K, 3) where the edges of triangles ``faces`` cross the horizontal plane at height ``z``."""
    v, f = np.asarray(vertices, float), np.asarray(faces, int)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    a, b = v[e[:, 0]], v[e[:, 1]]
    dz = b[:, 2] - a[:, 2]
    s = (z - a[:, 2]) / np.where(np.abs(dz) > 1e-12, dz, np.inf)
    ok = (s > 0.0) & (s < 1.0)
    return a[ok] + s[ok, None] * (b[ok] - a[ok])


def narrowest_xy(points: np.ndarray) -> tuple[float, np.ndarray, float]:
    """The footprint's narrowest width, its direction (unit (2,) xy) and the width across it (rotating calipers).

    The extent across is the footprint's length perpendicular to the narrowest direction: for a box in
    any yaw, its two side lengths, whatever the axis-aligned box of a turned pose says.
    """
    from scipy.spatial import ConvexHull  # lazy: module doc

    xy = np.asarray(points, float)[:, :2]
    hull = xy[ConvexHull(xy).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.c_[-edges[:, 1], edges[:, 0]] / np.linalg.norm(edges, axis=1, keepdims=True)
    proj = hull @ normals.T
    widths = proj.max(axis=0) - proj.min(axis=0)
    i = int(np.argmin(widths))
    n = normals[i]
    across = hull @ np.array([-n[1], n[0]])
    return float(widths[i]), n, float(across.max() - across.min())


def scale_object(obj: ObjectSpec, s: float) -> ObjectSpec:
    """``obj`` scaled uniformly by ``s`` about its origin (mass unchanged)."""

    def sp(p: Part) -> Part:
        if p.kind == "mesh":
            return replace(p, vertices=np.asarray(p.vertices, float) * s)
        return replace(
            p,
            size=tuple(float(x) * s for x in p.size),
            pos=cast(tuple[float, float, float], tuple(float(x) * s for x in p.pos)),
        )

    vis = None if obj.visual_vertices is None else np.asarray(obj.visual_vertices, float) * s
    return replace(obj, parts=[sp(p) for p in obj.parts], visual_vertices=vis)
