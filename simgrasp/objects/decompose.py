"""Convex decomposition with CoACD, the one place that calls it.

Used offline by ``build_household`` and by the importer (whose results are
cached); nothing on the simulation path imports this module.  Parameters are
CoACD's common defaults (see FACTS.md, "CoACD") with a fixed seed so a
decomposition is reproducible.
"""
from __future__ import annotations

import numpy as np

from simgrasp.objects.spec import Part

#: CoACD settings in common use; ``threshold`` and ``max_convex_hull`` are per call.
COACD_PARAMS = dict(preprocess_resolution=50, resolution=2000, mcts_nodes=20, mcts_iterations=100,
                    mcts_max_depth=3, seed=0)
#: MuJoCo collides hulls; more than this many vertices per hull only slows collision detection.
MAX_HULL_VERTICES = 64


def coacd_parts(mesh, threshold: float = 0.05, max_convex_hull: int = -1, preprocess: str = "auto",
                rgba=None) -> list[Part]:
    """Decompose a trimesh into convex mesh parts with CoACD.

    ``preprocess``: CoACD's manifold remeshing ("auto": only if the input is not
    manifold).  "off" is right for clean watertight meshes with thin walls
    (cups), which the 50-voxel remeshing would erase.
    """
    import coacd
    from scipy.spatial import ConvexHull

    coacd.set_log_level("error")
    cm = coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, int))
    hulls = coacd.run_coacd(cm, threshold=threshold, max_convex_hull=max_convex_hull, preprocess_mode=preprocess,
                            max_ch_vertex=MAX_HULL_VERTICES, **COACD_PARAMS)
    parts = []
    for v, _ in hulls:
        v = np.asarray(v, float)
        if len(v) < 4:
            continue
        try:
            hull = ConvexHull(v)
        except Exception:  # flat sliver: nothing to collide with
            continue
        if hull.volume > 1e-10:
            parts.append(Part("mesh", vertices=v[hull.vertices], rgba=rgba))
    if not parts:
        raise ValueError("CoACD returned no usable convex part")
    return parts
