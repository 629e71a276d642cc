"""Oracle grasps: computed from an object's known pose and geometry, for ANY ObjectSpec.

Used to validate the cell before any network exists, and as the upper-bound
baseline.  For a top-down parallel-jaw grasp only the object's footprint
matters: the collision-surface points in the world frame are projected on the
table plane and the narrowest width of their 2-D convex hull is found with
rotating calipers (for a convex polygon the minimum width is attained
perpendicular to one of its edges).  The jaws open along that width's
direction, centred on it; along the jaw direction the grasp passes through the
footprint's area centroid.  The tool centre point goes ``grasp_depth`` below
the object's top (half its height for flat objects), but never lower than
``min_tcp_height`` above the table (the fingertips reach about 1 cm below the
TCP).  Opening w_o = width + 2 * clearance (capped at the hand's 0.08 m),
closing w_c = mu * w_o (paper 7.1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgrasp.grasp.grasp import WorldGrasp
from simgrasp.gripper import MAX_WIDTH


@dataclass(frozen=True)
class OracleConfig:
    mu: float = 0.4
    clearance: float = 0.01  # m, per side, between an open jaw and the object
    grasp_depth: float = 0.03  # m below the object's top
    min_tcp_height: float = 0.015  # m above the table
    min_clearance: float = 0.002  # m per side; a footprint wider than MAX_WIDTH - 2 * this is ungraspable


def min_width(points_xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Narrowest width of the convex hull of 2-D points: (width, unit direction (2,), centre (2,)).

    The centre is the midpoint of the width along the direction, and the hull's
    area centroid across it.
    """
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points_xy, float)
    try:
        hull = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):  # degenerate (a line or a point): zero width
        c = pts.mean(axis=0)
        d = pts - c
        u = np.linalg.svd(d, full_matrices=False)[2][0] if len(pts) > 1 else np.array([1.0, 0.0])
        n = np.array([-u[1], u[0]])
        return 0.0, n, c
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.c_[-edges[:, 1], edges[:, 0]]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    proj = normals @ hull.T  # (edges, vertices)
    widths = proj.max(axis=1) - proj.min(axis=1)
    k = int(np.argmin(widths))
    n = normals[k]
    # area centroid of the hull polygon
    x, y = hull[:, 0], hull[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2.0
    c = np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)
    mid = 0.5 * (proj[k].max() + proj[k].min())
    centre = c + n * (mid - c @ n)
    return float(widths[k]), n, centre


def grasp_from_points(points_world: np.ndarray, table_z: float, config: OracleConfig = OracleConfig()) -> WorldGrasp | None:
    """Top-down grasp of an object given its world-frame surface points (N, 3); None if too wide."""
    pts = np.asarray(points_world, float)
    width, n, centre = min_width(pts[:, :2])
    if width > MAX_WIDTH - 2.0 * config.min_clearance:
        return None
    top, bottom = float(pts[:, 2].max()), float(pts[:, 2].min())
    z = top - min(config.grasp_depth, 0.5 * (top - bottom))
    z = max(z, table_z + config.min_tcp_height)
    w_o = min(width + 2.0 * config.clearance, MAX_WIDTH)
    yaw = float(np.arctan2(n[1], n[0]))
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2  # jaw symmetry: [-pi/2, pi/2)
    return WorldGrasp(position=np.array([centre[0], centre[1], z]), yaw=yaw, width_open=w_o,
                      width_close=config.mu * w_o, quality=1.0)


def oracle_grasps(cell, target: str | None = None, config: OracleConfig = OracleConfig()) -> list[tuple[str, WorldGrasp]]:
    """(object name, grasp) for ``target``, or for every graspable object in the workspace.

    Without a target the objects are ordered top of the pile first (highest
    top surface), the natural order for clearing clutter from above.
    """
    names = [target] if target is not None else [n for n in cell.active_objects() if cell.in_workspace(n)]
    table_z = cell.workspace.table_z
    found = []
    for name in names:
        pts = cell.object_vertices_world(name)
        g = grasp_from_points(pts, table_z, config)
        if g is not None:
            found.append((float(pts[:, 2].max()), name, g))
    found.sort(key=lambda t: -t[0])
    return [(name, g) for _, name, g in found]
