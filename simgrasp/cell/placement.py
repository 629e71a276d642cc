"""Putting objects on the table: a single object at a seeded stable pose, or a clutter dump.

Both work on a :class:`simgrasp.simulation.Cell` and are deterministic for a
given ``rng`` state (MuJoCo is deterministic for a given initial state).

**Single object** (:func:`place_single`, paper 8.1): a resting orientation --
the object's own z-up pose, or for procedural shapes a random stable pose of
its collision hull from ``trimesh.poses.compute_stable_poses`` weighted by its
probability -- a uniform random yaw, a uniform random (x, y) that keeps the
footprint inside the workspace, dropped from :data:`DROP_CLEARANCE` above the
table and settled to below :data:`SINGLE_V_TOL`.

**Clutter dump** (:func:`dump_clutter`, paper 8.2; the VGN/GIGA pile
procedure, docs/facts.md): a bottomless box of :data:`BOX_INNER` stands on the
workspace; the objects, in random orientations, are released at once from
about 0.2 m (stacked in non-overlapping bounding spheres above the box) and
settle (every speed < 0.01 m/s, checked every 0.25 s); then the box is
removed and the pile settles again on the table; objects whose centre left
the workspace are counted, reported and (by default) taken out.

The cell's model has no box, so the first phase runs in a copy of the cell's
own model (:func:`simgrasp.scene.build_spec`, same robot, table and physics)
with the four walls added; the settled state is copied into the cell -- that
copy *is* the box removal -- and the second phase runs in the cell itself.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco
import numpy as np

from simgrasp.errors import SimulationError
from simgrasp.objects.geometry import quat_to_mat
from simgrasp.objects.mjcf import object_vertices
from simgrasp.objects.placement import quat_mul, random_quat, resting_orientation, yaw_quat
from simgrasp.scene import build_spec

#: Single objects are dropped from this far above the table (m).
DROP_CLEARANCE = 0.003
#: Keep this much table between a single object's footprint and the workspace edge (m).
EDGE_MARGIN = 0.01
SETTLE_V_TOL = 0.01  # m/s, VGN's "at rest" (piles)
#: A lone object must be really still before a trial starts (curved fruit rocks
#: for a while below VGN's 1 cm/s): 1 mm/s.
SINGLE_V_TOL = 0.001
SINGLE_SETTLE_TIME = 2.0
#: Dump box: inner half sizes (m) -- a 32 cm square fits every household50 object
#: lying flat -- wall height and thickness; the drop height of the lowest object.
BOX_INNER = 0.16
BOX_HEIGHT = 0.25
BOX_WALL = 0.01
DROP_HEIGHT = 0.2
BOX_SETTLE_TIME = 3.0
PILE_SETTLE_TIME = 3.0  # VGN waits 2 s; household piles are taller and slide longer
DUMP_BOX_BODY = "dump_box"

#: VGN's pile (ethz-asl/vgn src/vgn/simulation.py, ``ClutterRemovalSim.generate_pile_scene``): the objects
#: are dropped one at a time, each at a random orientation over the central third of the workspace
#: (x, y uniform in [size/3, 2 size/3]), and each waits for rest up to 1 s (``wait_for_objects_to_rest(
#: timeout=1.0)``) before the next; VGN's box is ``box.urdf`` at 1.3x placed 2 cm in from the workspace's
#: corner.  ``box.urdf``'s own size is not in the code we read: the walls stand 2 cm inside the
#: workspace's edge (an assumption, said in docs/protocols.md).
VGN_PILE: dict[str, Any] = {"one_by_one": True, "box_margin": 0.02, "drop_fraction": 1.0 / 3.0, "drop_settle_time": 1.0}
#: VGN's packed scene (``generate_packed_scene``): at most 12 placement attempts; x, y uniform in
#: [0.08, 0.22] of the 0.30 m workspace (its centre +- 7 cm), upright at a random yaw, its lowest
#: point 2 mm over the table; an object that touches another is taken out again.
PACKED_ATTEMPTS = 12
PACKED_HALF = 0.07
PACKED_CLEARANCE = 0.002
#: VGN's ``wait_for_objects_to_rest``: 2 s at most, at rest below 1 cm/s.
REST_TIMEOUT = 2.0


@dataclass
class PlacementRecord:
    """Where :func:`place_single` put an object, after settling."""

    name: str
    pos: list[float]
    quat: list[float]
    settled: bool
    settle_time: float  # simulated seconds until at rest (or the timeout)


@dataclass
class DumpRecord:
    """Result of :func:`dump_clutter` (plain lists and numbers: JSON-ready)."""

    names: list[str]
    poses: dict[str, list[list[float]]]  # name -> [pos, quat] of objects left on the table
    n_out_of_workspace: int
    out_of_workspace: list[str]
    settled: bool  # the final pile came to rest (every speed < 0.01 m/s) before its timeout
    box_settled: bool  # the pile in the box came to rest before the box was removed (a ball
    # rolling between the walls can keep it moving; the box is removed at the timeout anyway)
    settle_time_box: float  # simulated s, in the box
    settle_time_pile: float  # simulated s, after the box is removed
    wall_time: float  # s, the whole dump
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------------- single object


def _settle_timed(cell, max_time: float, v_tol: float = SETTLE_V_TOL) -> tuple[bool, float]:
    t0 = float(cell.data.time)
    ok = cell.settle(max_time=max_time, v_tol=v_tol)
    return ok, float(cell.data.time) - t0


def place_single(
    cell, name: str, rng: np.random.Generator, orientation: str = "auto", settle_time: float = SINGLE_SETTLE_TIME
) -> PlacementRecord:
    """Put ``name`` alone-style at a random resting pose in the workspace and settle it.

    Other active objects are left where they are (call ``cell.reset()`` first
    for a lone object).
    """
    obj = cell.spec(name)
    q0 = resting_orientation(obj, rng, orientation)
    quat = quat_mul(yaw_quat(rng.uniform(-np.pi, np.pi)), q0)

    v = object_vertices(obj) @ quat_to_mat(quat).T
    ws = cell.workspace
    lo, hi = v[:, :2].min(0), v[:, :2].max(0)  # footprint relative to the body origin
    (x0, x1), (y0, y1) = ws.bounds
    xr = (x0 + EDGE_MARGIN - lo[0], x1 - EDGE_MARGIN - hi[0])
    yr = (y0 + EDGE_MARGIN - lo[1], y1 - EDGE_MARGIN - hi[1])
    # An object too long to fit with the margin is centred on that axis.
    x = rng.uniform(*xr) if xr[0] < xr[1] else (x0 + x1) / 2
    y = rng.uniform(*yr) if yr[0] < yr[1] else (y0 + y1) / 2
    z = ws.table_z - float(v[:, 2].min()) + DROP_CLEARANCE
    cell.set_object_pose(name, (x, y, z), quat)
    ok, t = _settle_timed(cell, settle_time, SINGLE_V_TOL)
    pos, q = cell.object_pose(name)
    return PlacementRecord(name, pos.tolist(), q.tolist(), ok, t)


# --------------------------------------------------------------------------- clutter dump


def _box_walls(spec, centre: Sequence[float], table_z: float, inner: float = BOX_INNER) -> None:
    """Add the dump box (4 static walls, bottomless, inner half size ``inner``) to an MjSpec."""
    body = spec.worldbody.add_body()
    body.name = DUMP_BOX_BODY
    body.pos = [float(centre[0]), float(centre[1]), table_z + BOX_HEIGHT / 2]
    a, t, h = inner, BOX_WALL / 2, BOX_HEIGHT / 2
    for i, (pos, size) in enumerate(
        (
            ((a + t, 0, 0), (t, a + 2 * t, h)),
            ((-a - t, 0, 0), (t, a + 2 * t, h)),
            ((0, a + t, 0), (a, t, h)),
            ((0, -a - t, 0), (a, t, h)),
        )
    ):
        g = body.add_geom()
        g.name = f"{DUMP_BOX_BODY}/wall{i}"
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.pos, g.size = list(pos), list(size)
        g.rgba = [0.6, 0.6, 0.65, 0.4]


def _dump_model(cell, inner: float = BOX_INNER):
    """The cell's model plus the box walls of inner half size ``inner`` (compiled per cell and size, kept on it)."""
    models = cell.__dict__.setdefault("_dump_box_models", {})
    model = models.get(inner)
    if model is None:
        # the arm or the floating hand, with the cell's contact exclusions (the same physics)
        spec, names = build_spec(cell.specs, cell.embodiment, cell.carrier_name, cell.config.contact_exclusions)
        if list(names) != cell.object_names():
            raise RuntimeError("dump model and cell disagree on object names")
        ws = cell.workspace
        _box_walls(spec, ws.center, ws.table_z, inner)
        model = models[inner] = spec.compile()
    return model


def _sync_scene_settings(m, cell) -> None:
    """The cell's parked / active settings (contacts, gravity compensation) copied into the box model ``m``."""
    src = cell.model
    ng = src.ngeom  # the walls are the last geoms, everything before matches the cell one-to-one
    m.geom_contype[:ng] = src.geom_contype
    m.geom_conaffinity[:ng] = src.geom_conaffinity
    m.body_gravcomp[: src.nbody] = src.body_gravcomp
    if src.nflex:
        m.flex_contype[:] = src.flex_contype
        m.flex_conaffinity[:] = src.flex_conaffinity


def _pile_top(m, d, names: Sequence[str], table_z: float) -> float:
    """The highest point of the named objects' bounding spheres in ``d`` (the table top if none)."""
    top = table_z
    for n in names:
        b = m.body(n).id
        g = np.flatnonzero(m.geom_bodyid == b)
        if len(g):
            top = max(top, float((d.geom_xpos[g, 2] + m.geom_rbound[g]).max()))
    return top


def _settle_in(m, d, dadr: list[int], max_time: float, chunk: int, dt: float, what: str) -> tuple[bool, float]:
    """Step ``d`` in chunks until every listed body is under :data:`SETTLE_V_TOL` or ``max_time`` passed."""
    t, settled = 0.0, False
    while t < max_time - 1e-9:
        mujoco.mj_step(m, d, nstep=chunk)
        t += chunk * dt
        if not np.all(np.isfinite(d.qpos)):
            raise SimulationError(f"clutter dump unstable {what} after {t:.2f} s (NaN)")
        v = np.linalg.norm(np.array([d.qvel[a : a + 3] for a in dadr]), axis=1)
        if v.max() < SETTLE_V_TOL:
            settled = True
            break
    return settled, t


def _spawn_poses(cell, names: list[str], rng: np.random.Generator) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Random orientations and positions over the box; bounding spheres never overlap."""

    ws = cell.workspace
    cx, cy = ws.center
    placed: list[tuple[np.ndarray, float]] = []
    poses = {}
    for n in names:
        quat = random_quat(rng)
        v = object_vertices(cell.spec(n)) @ quat_to_mat(quat).T
        r = float(np.linalg.norm(v, axis=1).max())
        reach = max(BOX_INNER - 0.5 * r, 0.0)  # centre well inside the box
        xy = np.array([cx, cy]) + rng.uniform(-reach, reach, 2)
        z = ws.table_z + DROP_HEIGHT + r
        for c, rc in placed:  # stack above anything it would overlap
            dxy = np.linalg.norm(c[:2] - xy)
            if dxy < r + rc:
                z = max(z, c[2] + np.sqrt((r + rc) ** 2 - dxy**2) + 0.002)
        placed.append((np.array([xy[0], xy[1], z]), r))
        poses[n] = (np.array([xy[0], xy[1], z]), quat)
    return poses


def dump_clutter(
    cell,
    names: Sequence[str],
    rng: np.random.Generator,
    remove_outside: bool = True,
    box_settle_time: float = BOX_SETTLE_TIME,
    pile_settle_time: float = PILE_SETTLE_TIME,
    one_by_one: bool = False,
    box_margin: float | None = None,
    drop_fraction: float | None = None,
    drop_settle_time: float = 1.0,
) -> DumpRecord:
    """Dump ``names`` (objects of ``cell``) into a box on the workspace, remove the box, settle.

    Other objects of the cell are parked.  Objects whose centre ends outside
    the workspace are reported and, with ``remove_outside``, taken out of the
    scene (VGN removes them).  Deterministic for a given ``rng`` state.

    The default releases every object at once over a box of :data:`BOX_INNER`.  ``one_by_one`` is
    VGN's pile (:data:`VGN_PILE`): each object is dropped alone over the central ``drop_fraction`` of
    the workspace (its lowest point at least :data:`DROP_HEIGHT` up and clear of the pile) and waits up
    to ``drop_settle_time`` for rest; ``box_margin``: the box's walls stand this far inside the
    workspace's edge (None: :data:`BOX_INNER`).
    """
    t_wall = time.perf_counter()
    names = list(names)
    if len(set(names)) != len(names):
        raise ValueError("dump_clutter: names must be distinct")
    cell.reset()
    ws = cell.workspace
    inner = BOX_INNER if box_margin is None else float(min(ws.half)) - box_margin
    m = _dump_model(cell, inner)
    src_m, src_d = cell.model, cell.data
    dadr = [int(m.jnt_dofadr[m.joint(f"{n}/free").id]) for n in names]
    chunk = max(1, int(round(0.25 / cell.dt)))
    if not one_by_one:
        poses = _spawn_poses(cell, names, rng)
        for n, (p, q) in poses.items():
            cell.set_object_pose(n, p, q)
    # Phase 1, in the box: the cell's state and its parked/active geom settings in the walled model.
    _sync_scene_settings(m, cell)
    d = mujoco.MjData(m)
    d.qpos[:] = src_d.qpos
    d.qvel[:] = src_d.qvel
    d.ctrl[:] = src_d.ctrl
    d.act[:] = src_d.act
    mujoco.mj_forward(m, d)
    if one_by_one:
        t_box, settled_box = 0.0, True
        (cx, cy), reach = ws.center, float(min(ws.half)) * (drop_fraction if drop_fraction is not None else 1.0)
        for k, n in enumerate(names):
            quat = random_quat(rng)
            xy = np.array([cx, cy]) + rng.uniform(-reach, reach, 2)
            r = float(np.linalg.norm(object_vertices(cell.spec(n)), axis=1).max())
            z = max(ws.table_z + DROP_HEIGHT, _pile_top(m, d, names[:k], ws.table_z) + 0.002) + r
            cell.set_object_pose(n, (xy[0], xy[1], z), quat)  # un-parks it in the cell's model
            _sync_scene_settings(m, cell)
            qa = int(m.jnt_qposadr[m.joint(f"{n}/free").id])
            d.qpos[qa : qa + 7] = src_d.qpos[qa : qa + 7]
            d.qvel[dadr[k] : dadr[k] + 6] = 0.0
            mujoco.mj_forward(m, d)
            ok, t = _settle_in(m, d, dadr[: k + 1], drop_settle_time, chunk, cell.dt, "in the box")
            t_box += t
            settled_box = settled_box and ok
    else:
        settled_box, t_box = _settle_in(m, d, dadr, box_settle_time, chunk, cell.dt, "in the box")

    # Box removal: the settled pile goes back into the cell, which has no walls.
    src_d.qpos[:] = d.qpos
    src_d.qvel[:] = d.qvel
    src_d.act[:] = d.act
    mujoco.mj_forward(src_m, src_d)
    # Phase 2, on the table (VGN's remove-and-wait): objects that leave the
    # workspace are taken out as soon as they do, so one ball rolling on the
    # floor does not keep the pile "moving".
    out: list[str] = []
    t_pile, settled_pile = 0.0, False
    while t_pile < pile_settle_time - 1e-9:
        t0 = float(cell.data.time)
        still = cell.settle(max_time=0.25, v_tol=SETTLE_V_TOL)
        t_pile += float(cell.data.time) - t0
        gone = _take_out_leavers(cell, names, out, remove_outside)
        if still and (not gone or not remove_outside):
            settled_pile = True
            break
    return DumpRecord(
        names=names,
        poses=_poses(cell, [n for n in names if n not in out] if remove_outside else names),
        n_out_of_workspace=len(out),
        out_of_workspace=out,
        settled=bool(settled_pile),
        box_settled=bool(settled_box),
        settle_time_box=round(t_box, 4),
        settle_time_pile=round(t_pile, 4),
        wall_time=time.perf_counter() - t_wall,
    )


def _poses(cell, names: Sequence[str]) -> dict[str, list[list[float]]]:
    """name -> [pos, quat] of each named object as it is now (a :class:`DumpRecord`'s ``poses``)."""
    out = {}
    for n in names:
        p, q = cell.object_pose(n)
        out[n] = [p.tolist(), q.tolist()]
    return out


def _take_out_leavers(cell, names: Sequence[str], out: list[str], remove_outside: bool) -> list[str]:
    """The objects of ``names`` that have left the workspace since the last call (appended to ``out``);
    with ``remove_outside`` they are taken out of the scene, as VGN's ``remove_and_wait`` does.  One home
    for the rule both the dump's table phase and the packed scene's waits apply."""
    active = set(cell.active_objects())
    gone = [n for n in names if n not in out and n in active and not cell.in_workspace(n)]
    out += gone
    if remove_outside:
        for n in gone:
            cell.remove_object(n)
    return gone


def _remove_and_wait(cell, names: Sequence[str], out: list[str], remove_outside: bool) -> tuple[bool, float]:
    """VGN's ``remove_and_wait``: wait for rest (at most :data:`REST_TIMEOUT`), take out the objects that left
    the workspace (appended to ``out``), and wait again while that removed any."""
    t_all = 0.0
    while True:
        ok, t = _settle_timed(cell, REST_TIMEOUT)
        t_all += t
        gone = _take_out_leavers(cell, names, out, remove_outside)
        if not gone or not remove_outside:
            return ok, t_all


def place_packed(
    cell,
    names: Sequence[str],
    rng: np.random.Generator,
    attempts: int = PACKED_ATTEMPTS,
    remove_outside: bool = True,
) -> DumpRecord:
    """VGN's packed scene (:data:`PACKED_ATTEMPTS`, :data:`PACKED_HALF`): objects stood upright side by side.

    Up to ``attempts`` times, while fewer than all of ``names`` stand: a random one of those not placed
    yet, at a random (x, y) within :data:`PACKED_HALF` of the workspace centre, upright (its own z-up
    frame, as VGN loads a URDF) at a random yaw, its lowest point :data:`PACKED_CLEARANCE` over the
    table; if it touches another object it is taken out again (VGN restores the state), else the scene
    waits for rest and objects outside the workspace are taken out.  VGN draws each attempt's object from
    its whole pool; here they are the episode's drawn objects, each placed at most once.
    """
    t_wall = time.perf_counter()
    names = list(names)
    if len(set(names)) != len(names):
        raise ValueError("place_packed: names must be distinct")
    cell.reset()
    ws = cell.workspace
    placed: list[str] = []
    out: list[str] = []
    rejected = 0
    settled, t_rest = True, 0.0
    for _ in range(attempts):
        pool = [n for n in names if n not in placed]
        if not pool:
            break
        n = pool[int(rng.integers(len(pool)))]
        xy = np.asarray(ws.center) + rng.uniform(-PACKED_HALF, PACKED_HALF, 2)
        quat = yaw_quat(rng.uniform(0.0, 2.0 * np.pi))
        snap = cell.snapshot()
        cell.set_object_pose(n, (xy[0], xy[1], cell.resting_height(n, quat) + PACKED_CLEARANCE), quat)
        if cell.contacts.objects_touching(cell.data, cell.object_names().index(n)):
            cell.remove_object(n)
            cell.restore(snap)
            rejected += 1
            continue
        placed.append(n)
        ok, t = _remove_and_wait(cell, placed, out, remove_outside)
        settled, t_rest = settled and ok, t_rest + t
    return DumpRecord(
        names=names,
        poses=_poses(cell, [n for n in placed if n not in out] if remove_outside else placed),
        n_out_of_workspace=len(out),
        out_of_workspace=out,
        settled=bool(settled),
        box_settled=True,  # no box
        settle_time_box=0.0,
        settle_time_pile=round(t_rest, 4),
        wall_time=time.perf_counter() - t_wall,
        extra={"not_placed": [n for n in names if n not in placed], "rejected_touching": rejected},
    )
