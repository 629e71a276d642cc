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


def _run_coacd(vertices: np.ndarray, faces: np.ndarray, kwargs: dict) -> list[np.ndarray]:
    import coacd

    coacd.set_log_level("error")
    return [np.asarray(v, float) for v, _ in coacd.run_coacd(coacd.Mesh(vertices, faces), **kwargs)]


def _child(conn, vertices, faces, kwargs) -> None:  # pragma: no cover - runs in a subprocess
    conn.send(_run_coacd(vertices, faces, kwargs))
    conn.close()


def _run_coacd_limited(vertices: np.ndarray, faces: np.ndarray, kwargs: dict, timeout: float) -> list[np.ndarray]:
    """CoACD in a child process that is stopped after ``timeout`` s.

    CoACD is chaotic: coordinates that differ by 5e-9 m can take it from 20 s
    to many minutes, and a C call cannot be interrupted in-process.  A child
    also keeps a CoACD crash from killing the caller.
    """
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, vertices, faces, kwargs), daemon=True)
    proc.start()
    send.close()
    try:
        if not recv.poll(timeout):
            raise TimeoutError(f"CoACD did not finish within {timeout:g} s")
        try:
            return recv.recv()
        except EOFError:
            raise RuntimeError(f"CoACD crashed (exit code {proc.join(5) or proc.exitcode})") from None
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(5)
        recv.close()


def coacd_parts(mesh, threshold: float = 0.05, max_convex_hull: int = -1, preprocess: str = "auto",
                rgba=None, timeout: float | None = None) -> list[Part]:
    """Decompose a trimesh into convex mesh parts with CoACD.

    ``preprocess``: CoACD's manifold remeshing ("auto": only if the input is not
    manifold).  "off" is right for clean watertight meshes with thin walls
    (cups), which the 50-voxel remeshing would erase.  With ``timeout`` (s),
    CoACD runs in a child process and TimeoutError is raised when it overruns.
    """
    from scipy.spatial import ConvexHull

    kwargs = dict(threshold=threshold, max_convex_hull=max_convex_hull, preprocess_mode=preprocess,
                  max_ch_vertex=MAX_HULL_VERTICES, **COACD_PARAMS)
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, int)
    hulls = _run_coacd(v, f, kwargs) if timeout is None else _run_coacd_limited(v, f, kwargs, timeout)
    parts = []
    for v in hulls:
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
