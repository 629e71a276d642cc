"""Turn an :class:`ObjectSpec` into MuJoCo bodies through ``mujoco.MjSpec``.

One object = one body with a free joint and one collision geom per convex
:class:`Part` (mesh parts become mesh assets; MuJoCo collides their convex
hull, which is exactly what a convex part is).  The object's mass is spread
over the parts in proportion to their volume, so a decomposed object gets the
centre of mass and inertia of a uniform solid.  Every collision geom uses
``condim`` 4 (sliding + torsional friction: without torsion a pinched object
spins freely about the jaw axis) and the object's sliding friction, which
wins over the pads' and the table's (see :data:`PRIORITY`).

If the spec has a visual mesh it is added as a render-only geom (group
:data:`VISUAL_GROUP`, no contacts, no mass) and the collision geoms move to
:data:`COLLISION_GROUP`, which MuJoCo's renderer hides by default; the camera
then sees the true non-convex surface while the physics uses the parts.

Names inside the model, for a body called ``name``: body ``name``, joint
``name/free``, collision geoms ``name/c0 .. name/cN``, meshes
``name/m0 ..``, visual geom and mesh ``name/visual``.

A *deformable* object (``ObjectSpec.material.deformable``) is a free body that
carries a MuJoCo flex (``flexcomp`` with ``dof="trilinear"``) instead of rigid
collision geoms: the flex surface (the visual mesh, or the hull of the parts)
collides and renders, and its shape follows a grid of control nodes spanning
the object's bounding box (its :class:`~simgrasp.objects.flexcal.FlexForm`: by
default 2 x 2 x 3 nodes, :data:`~simgrasp.objects.flexcal.DEFAULT_FORM`).  Nodes of
the base are pinned to the body (the 4 of the default form), whose free joint
carries the rigid motion; the others (24 dofs by default) deform it, in any
direction, so a squeeze at any yaw compresses it.  The flex's Young's modulus is the one that gives the
material's lumped squeeze stiffness ``k`` across the object's narrowest
horizontal width W, ``E = k W / (D H)`` for a block W x D x H, and its
damping gives the squeeze mode the material's damping ratio.  Names: flex
``name/flex``, node bodies ``name/flex_i_j_k``.

scipy, trimesh and cv2 are imported in the functions that use them (mesh volumes, flex surfaces,
textures): every scene the cell builds imports this module, and a rigid scene of primitives needs none.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import cast

import mujoco
import numpy as np

from simgrasp import ASSETS
from simgrasp.objects.flexcal import flex_form, young_factor
from simgrasp.objects.spec import ObjectSpec, Part, part_vertices

#: Geom groups, MuJoCo Menagerie convention: 2 = visual, 3 = collision (hidden when a visual exists).
VISUAL_GROUP = 2
COLLISION_GROUP = 3
#: Torsional and rolling friction that go with an object's sliding friction (MuJoCo defaults).
TORSIONAL_FRICTION = 0.005
ROLLING_FRICTION = 0.0001
#: condim 4: sliding + torsional friction (see docs/facts.md, "Contact settings").
CONDIM = 4
#: Object geoms outrank the finger pads (priority 1) and the table (0), so a contact
#: takes the object's friction: ``ObjectSpec.friction`` is the coefficient of the
#: object's surface against rubber pads and the table.  With equal priorities MuJoCo
#: takes the larger friction of the two geoms, and the pads' 1.0 would make every
#: object, slippery or not, equally easy to hold.
PRIORITY = 2
#: The higher-priority geom also sets solref, so objects carry the pads' stiff 5 ms
#: time constant (>= 2 timesteps at 2 ms): little penetration under a 70 N squeeze.
SOLREF = (0.005, 1.0)

_KIND_TO_GEOM = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}


def _check_part(part: Part, obj_name: str) -> None:
    if part.kind not in _KIND_TO_GEOM:
        raise ValueError(f"object {obj_name!r}: unknown part kind {part.kind!r}")
    if part.kind == "mesh":
        v = np.asarray(part.vertices, float) if part.vertices is not None else np.zeros((0, 3))
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
            raise ValueError(f"object {obj_name!r}: a mesh part needs >= 4 finite (N, 3) vertices")
    else:
        need = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1}[part.kind]
        if len(part.size) < need or not all(s > 0 for s in part.size[:need]):
            raise ValueError(f"object {obj_name!r}: {part.kind} part needs {need} positive sizes, got {part.size}")


def part_volume(part: Part) -> float:
    """Volume in m^3 of one convex part (the hull for a mesh part)."""
    s = part.size
    if part.kind == "box":
        return 8.0 * s[0] * s[1] * s[2]
    if part.kind == "cylinder":
        return np.pi * s[0] ** 2 * 2.0 * s[1]
    if part.kind == "capsule":
        return np.pi * s[0] ** 2 * 2.0 * s[1] + 4.0 / 3.0 * np.pi * s[0] ** 3
    if part.kind == "sphere":
        return 4.0 / 3.0 * np.pi * s[0] ** 3
    from scipy.spatial import ConvexHull  # lazy: module doc

    return float(ConvexHull(np.asarray(part.vertices, float)).volume)


def object_vertices(obj: ObjectSpec) -> np.ndarray:
    """Surface points of all collision parts of ``obj`` in its own frame (N, 3)."""
    return np.concatenate([part_vertices(p) for p in obj.parts])


#: Radius of the flex surface (m): the contact skin of its triangles.  The surface is moved
#: inwards by it (:func:`flex_surface`), so the skin is where the object's surface is.  A thin
#: wall (a cup's) gets half its thickness instead (:func:`flex_radius`).
FLEX_RADIUS = 0.002
#: Normals this opposed (cosine) mark the other face of a wall (:func:`flex_radius`).
WALL_OPPOSED = -0.7
#: Vertex spacing of a flex surface (m), under the 17 mm finger pad: a pad always meets vertices
#: (MuJoCo finds flex contacts near the flex's vertices: a pad between sparse vertices passes
#: through the surface).  A visual mesh (cups) is refined until no edge is longer than
#: FLEX_MESH_EDGE: its two walls, a wall apart, meet the pads together.
FLEX_SPACING = 0.012
FLEX_MESH_EDGE = 0.02
#: Contact softness of a flex surface.  MuJoCo's soft contacts scale with the mass behind them,
#: and a flex vertex carries a few grams: with the rigid objects' 5 ms the pads sink 4 mm into
#: a squeezed wall and cross it.  One timestep and a high impedance keep them within 0.1 mm.
FLEX_SOLREF = (0.002, 1.0)
FLEX_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: Poisson's ratio of the lumped flex block: cups and foams ovalise when squeezed, as a
#: block with nu = 0.3 bulges; the exact value barely changes the squeeze stiffness.
FLEX_POISSON = 0.3


def physics_spec() -> mujoco.MjSpec:
    """An empty spec with the workcell's physics options (``<option>`` and ``<size>`` of assets/workcell.xml).

    For side scenes (settling tests of an object set) that must integrate as the cell does:
    the options are read from the one file that states them, not restated.
    """
    root = ET.parse(ASSETS / "workcell.xml").getroot()
    option = root.find("option")
    if option is None:
        raise ValueError(f"{ASSETS / 'workcell.xml'} has no <option> element")
    parts = [ET.tostring(e, encoding="unicode") for e in (option, root.find("size")) if e is not None]
    return mujoco.MjSpec.from_string(f"<mujoco>{''.join(parts)}</mujoco>")


def flex_id(model: mujoco.MjModel, name: str) -> int:
    """Id of the flex of the deformable object whose body is ``name`` (-1 if it has none)."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, f"{name}/flex")


def _bisect_to(vertices: np.ndarray, faces: np.ndarray, max_edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Split every triangle along its longest edge until no edge is longer than ``max_edge``.

    Unlike uniform 1-to-4 subdivision this refines long thin triangles (a can's side) only along
    their long side, so the vertex count follows the surface area.  Neighbours may not split an
    edge alike (T-junctions); contacts and rendering do not need a conforming mesh.
    """
    verts = [tuple(v) for v in np.asarray(vertices, float)]
    index = {v: i for i, v in enumerate(verts)}

    def vid(p) -> int:
        key = tuple(np.round(p, 9))
        if key not in index:
            index[key] = len(verts)
            verts.append(key)
        return index[key]

    out = []
    stack = [tuple(int(i) for i in f) for f in faces]
    while stack:
        a, b, c = stack.pop()
        pa, pb, pc = (np.asarray(verts[i]) for i in (a, b, c))
        edges = (
            (np.linalg.norm(pb - pa), a, b, c),
            (np.linalg.norm(pc - pb), b, c, a),
            (np.linalg.norm(pa - pc), c, a, b),
        )
        length, i, j, k = max(edges)
        if length <= max_edge:
            out.append((a, b, c))
            continue
        m = vid(0.5 * (np.asarray(verts[i]) + np.asarray(verts[j])))
        stack += [(i, m, k), (m, j, k)]
    return np.asarray(verts, float), np.asarray(out, int)


def _shrunk_hull(points: np.ndarray, offset: float):
    """The convex hull of ``points`` with each face moved ``offset`` inwards (a trimesh)."""
    import trimesh  # lazy: module doc
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    hull = ConvexHull(points)
    eq = hull.equations.copy()
    eq[:, 3] += offset  # n . x + d <= 0  ->  n . x + d + offset <= 0
    inner = HalfspaceIntersection(eq, points[hull.vertices].mean(axis=0)).intersections
    return trimesh.convex.convex_hull(inner)


def _even_hull(hull, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """A convex hull remeshed with vertices about ``spacing`` apart (a conforming, planar-faced mesh).

    Every hull edge gets points ``spacing`` apart (shared by its two faces),
    every face seeded interior points at least 0.7 ``spacing`` from any other
    (a fixed-seed dart throw), and each face is triangulated in its own plane.
    """
    from scipy.spatial import Delaunay  # lazy: module doc

    rng = np.random.default_rng(0)
    verts = [np.asarray(v, float) for v in hull.vertices]
    edge_pts: dict[tuple[int, int], list[int]] = {}
    for a, b in hull.edges_unique:
        pa, pb = hull.vertices[a], hull.vertices[b]
        n = max(1, int(np.ceil(np.linalg.norm(pb - pa) / spacing)))
        ids = [int(a)]
        for k in range(1, n):
            verts.append(pa + (pb - pa) * k / n)
            ids.append(len(verts) - 1)
        edge_pts[(int(a), int(b))] = ids + [int(b)]
        edge_pts[(int(b), int(a))] = (ids + [int(b)])[::-1]
    faces = []
    for tri in hull.faces:
        a, b, c = (int(t) for t in tri)
        ring = edge_pts[(a, b)][:-1] + edge_pts[(b, c)][:-1] + edge_pts[(c, a)][:-1]
        pts = [verts[k] for k in ring]
        pa, pb, pc = verts[a], verts[b], verts[c]
        area = 0.5 * np.linalg.norm(np.cross(pb - pa, pc - pa))
        ids = list(ring)
        for _ in range(int(3 * area / spacing**2)):
            u, v = rng.random(2)
            if u + v > 1:
                u, v = 1 - u, 1 - v
            q = pa + u * (pb - pa) + v * (pc - pa)
            if min(np.linalg.norm(np.asarray(pts) - q, axis=1)) >= 0.7 * spacing:
                pts.append(q)
                verts.append(q)
                ids.append(len(verts) - 1)
        # triangulate in the face's plane
        e1 = (pb - pa) / np.linalg.norm(pb - pa)
        nrm = np.cross(pb - pa, pc - pa)
        e2 = np.cross(nrm / np.linalg.norm(nrm), e1)
        uv = np.array([[np.dot(p - pa, e1), np.dot(p - pa, e2)] for p in pts])
        for t in Delaunay(uv).simplices:
            t = [ids[k] for k in t]
            # outward, like the hull's face
            if np.dot(np.cross(verts[t[1]] - verts[t[0]], verts[t[2]] - verts[t[0]]), nrm) < 0:
                t = t[::-1]
            faces.append(t)
    return np.asarray(verts), np.asarray(faces, int)


def flex_surface(obj: ObjectSpec) -> tuple[np.ndarray, np.ndarray]:
    """The surface (vertices (N, 3), triangles (M, 3)) a deformable's flex is made of.

    The visual mesh where there is one (a cup keeps its open, concave shape),
    else the convex hull of the collision parts; refined so that no edge is
    longer than :data:`FLEX_SPACING` (the pads meet a flex through its
    vertices), and moved inwards by the skin radius.
    """
    if obj.visual_vertices is None or obj.visual_faces is None:
        # the hull with every face moved inwards by the skin radius, then remeshed evenly
        return _even_hull(_shrunk_hull(object_vertices(obj), FLEX_RADIUS), FLEX_SPACING)
    return _skin(*_visual_flex_surface(obj))


def _skin(v: np.ndarray, f: np.ndarray, n: np.ndarray, radius: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A visual flex surface moved inwards by its skin radius (:func:`flex_radius` unless given) along its normals."""
    # without this the skin would make the object 2 radii wider than the nodes that carry its strain
    return v - (flex_radius(v, n) if radius is None else radius) * n, f


def flex_radius(vertices: np.ndarray, normals: np.ndarray) -> float:
    """The skin radius (m) of a flex surface: :data:`FLEX_RADIUS`, or half the median wall of a thin shell.

    Each face is moved inwards by the radius so that its skin lies on the surface; both faces
    of a wall thinner than two radii would cross (a scanned cup's 1.4-1.8 mm wall, moved 2 mm
    each way, puts its inner face's skin 2 mm outside the outer one).  The wall at a vertex is
    the depth, along its inward normal, of the nearest vertex within 3 radii whose normal is
    opposed (the other face); where most vertices have one (a shell, not a solid), the radius
    is half the median wall, so the two faces meet in the wall's middle.
    """
    from scipy.spatial import cKDTree  # lazy: module doc

    v, n = np.asarray(vertices, float), np.asarray(normals, float)
    walls = []
    for i, near in enumerate(cKDTree(v).query_ball_point(v, r=3.0 * FLEX_RADIUS)):
        j = np.asarray(near, int)
        j = j[n[j] @ n[i] < WALL_OPPOSED]
        depth = (v[i] - v[j]) @ n[i]
        depth = depth[depth > 0.0]
        if len(depth):
            walls.append(float(depth.min()))
    if len(walls) < 0.5 * len(v):
        return FLEX_RADIUS
    return min(FLEX_RADIUS, 0.5 * float(np.median(walls)))


def _visual_flex_surface(obj: ObjectSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The visual mesh refined for a flex: vertices on the visual surface, triangles, vertex normals."""
    import trimesh  # lazy: module doc

    mesh = trimesh.Trimesh(np.asarray(obj.visual_vertices, float), np.asarray(obj.visual_faces, int), process=True)
    normals = dict(zip(map(tuple, np.round(mesh.vertices, 9)), mesh.vertex_normals))
    v, f = _bisect_to(mesh.vertices, mesh.faces, FLEX_MESH_EDGE)
    # new vertices take their triangle's normal (they lie on it); old ones keep the mesh's
    n = np.zeros_like(v)
    tri_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    tri_n /= np.maximum(np.linalg.norm(tri_n, axis=1, keepdims=True), 1e-12)
    for k in range(3):
        np.add.at(n, f[:, k], tri_n)
    for i, p in enumerate(v):
        old = normals.get(tuple(np.round(p, 9)))
        if old is not None:
            n[i] = old
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return v, f, n


def _barycentric(tri: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (..., 3) of points ``p`` (..., 3) projected on triangles ``tri`` (..., 3, 3)."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = (v0 * v0).sum(-1), (v0 * v1).sum(-1), (v1 * v1).sum(-1)
    d20, d21 = (v2 * v0).sum(-1), (v2 * v1).sum(-1)
    den = np.where(np.abs(d00 * d11 - d01 * d01) > 1e-30, d00 * d11 - d01 * d01, 1e-30)
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    return np.stack([1.0 - v - w, v, w], axis=-1)


def flex_texcoords(
    obj: ObjectSpec, surface: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """Texture coordinates of the flex :func:`flex_surface` makes of ``obj``: (uv (3M, 2), per-corner index (M, 3)).

    None without a textured visual mesh.  Each flex triangle lies inside one triangle of the
    visual mesh (the flex surface only bisects them, before its skin offset), so its corners take
    that triangle's UVs, interpolated at their barycentric coordinates: per corner, not per
    vertex, so a vertex on a texture seam gets the UV of each side (as the rigid visual mesh
    does) instead of a smear.
    """
    if obj.texture is None or obj.visual_uv is None or obj.visual_vertices is None or obj.visual_faces is None:
        return None
    from scipy.spatial import cKDTree  # lazy: module doc

    # ``surface``: the (vertices, triangles) of :func:`_visual_flex_surface` when the caller has them
    verts, faces = surface if surface is not None else _visual_flex_surface(obj)[:2]

    vis_v = np.asarray(obj.visual_vertices, float)
    vis_f = np.asarray(obj.visual_faces, int)
    vis_uv = np.asarray(obj.visual_uv, float)
    tris = vis_v[vis_f]  # (N, 3, 3)
    corners = verts[faces]  # (M, 3, 3)
    centre = corners.mean(axis=1)
    # candidates: the visual triangles with the nearest centroids; the source is the one the
    # centroid projects into (all barycentrics >= 0) at the least distance from its plane
    k = min(32, len(tris))
    _, cand = cKDTree(tris.mean(axis=1)).query(centre, k=k)
    cand = np.asarray(cand).reshape(len(centre), k)
    b = _barycentric(tris[cand], centre[:, None, :])  # (M, k, 3)
    e1, e2 = tris[cand, 1] - tris[cand, 0], tris[cand, 2] - tris[cand, 0]
    nrm = np.cross(e1, e2)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=-1, keepdims=True), 1e-15)
    plane = np.abs(np.einsum("mkd,mkd->mk", centre[:, None, :] - tris[cand, 0], nrm))
    size = np.sqrt(np.linalg.norm(np.cross(e1, e2), axis=-1))
    score = plane + np.clip(-b, 0.0, None).sum(axis=-1) * size
    tri = cand[np.arange(len(centre)), np.argmin(score, axis=1)]
    bary = np.stack([_barycentric(tris[tri], corners[:, j]) for j in range(3)], axis=1)
    uv = np.einsum("mkj,mjd->mkd", bary, vis_uv[vis_f[tri]])
    # image rows run top to bottom, OBJ's v bottom to top (as for a rigid visual mesh)
    uv = uv.reshape(-1, 2) * [1.0, -1.0] + [0.0, 1.0]
    return uv, np.arange(3 * len(faces)).reshape(-1, 3)


def flex_pins(nx: int, ny: int, nz: int, layout: str = "base", long_axis: int = 0) -> list[int]:
    """Indices of the flex nodes pinned to the object's body (:data:`simgrasp.objects.flexcal.PIN_LAYOUTS`).

    "base": the base layer (k = 0).  "base_ends": the base layer's first and last rows along
    ``long_axis`` (0: x, 1: y), the rows a squeeze across the narrow side does not reach.
    """
    idx = [(i, j) for i in range(nx) for j in range(ny)]
    if layout == "base_ends":
        n = (nx, ny)[long_axis]
        idx = [(i, j) for i, j in idx if (i, j)[long_axis] in (0, n - 1)]
    elif layout != "base":
        raise ValueError(f"unknown flex pin layout {layout!r}")
    return [(i * ny + j) * nz for i, j in idx]


def flex_block(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower corner and size (3,) of the box spanned by a flex's control nodes."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    return lo, hi - lo


def flex_young(obj: ObjectSpec, size: np.ndarray) -> float:
    """Young's modulus (Pa) of the flex block that gives ``obj.material.stiffness`` across its narrow side.

    The block formula ``E = k W / (D H)`` times the object's measured factor
    (:func:`simgrasp.objects.flexcal.young_factor`): what makes the pads meet the card's stiffness.
    """
    w, d = sorted(size[:2])
    # a deformable material always has a positive stiffness (Material checks it)
    return float(cast(float, obj.material.stiffness)) * w / (d * size[2]) * young_factor(obj)


def _add_deformable(spec: mujoco.MjSpec, obj: ObjectSpec, name: str, pos, quat) -> None:
    mat = obj.material
    raw = _visual_flex_surface(obj) if obj.visual_vertices is not None and obj.visual_faces is not None else None
    radius = FLEX_RADIUS if raw is None else flex_radius(raw[0], raw[2])
    verts, faces = flex_surface(obj) if raw is None else _skin(*raw, radius)  # the visual surface is refined once
    lo, size = flex_block(verts)
    young = flex_young(obj, size)
    k = float(cast(float, mat.stiffness))  # deformable: set (Material checks it)
    form = flex_form(obj)
    nx, ny, nz = (c + 1 for c in form.cells)
    pins = flex_pins(nx, ny, nz, form.pins, long_axis=int(size[1] > size[0]))
    # the body carries the pinned nodes' share of the mass (4 of 12 for the default form)
    body_share = len(pins) / (nx * ny * nz)
    # Damping of MuJoCo's flex elasticity is stiffness-proportional (seconds): c / k = 2 zeta / omega
    # for the squeeze mode, whose mass is the nodes' mass.
    m_nodes = obj.mass * (1.0 - body_share)
    damping = 2.0 * mat.damping_ratio / np.sqrt(k / m_nodes)
    rgba = " ".join(f"{v:g}" for v in obj.rgba)
    pts = " ".join(f"{v:.6f}" for v in verts.ravel())
    els = " ".join(str(int(v)) for v in faces.ravel())
    body_mass = obj.mass * body_share
    # a hull (boxes, tubes) is rendered with flat facets; a visual mesh (cups) smooth
    flat = "false" if obj.visual_vertices is not None else "true"
    # the pinned base as a slab a fifth of the object's height (its inertia must be a valid solid's)
    com = lo + size * np.array([0.5, 0.5, 0.1])
    sx, sy, sz = size[0], size[1], 0.2 * size[2]
    ixx, iyy, izz = (body_mass * (b**2 + c**2) / 12.0 for b, c in ((sy, sz), (sx, sz), (sx, sy)))
    xml = f"""<mujoco><worldbody><body name="body">
  <freejoint name="free"/>
  <inertial pos="{com[0]:.6f} {com[1]:.6f} {com[2]:.6f}" mass="{body_mass:.6g}"
            diaginertia="{ixx:.6g} {iyy:.6g} {izz:.6g}"/>
  <flexcomp name="flex" type="direct" dim="2" dof="trilinear"
            cellcount="{" ".join(map(str, form.cells))}" point="{pts}" element="{els}"
            mass="{m_nodes:.6g}" radius="{radius:.6g}" rgba="{rgba}" flatskin="{flat}">
    <elasticity young="{young:.6g}" poisson="{FLEX_POISSON}" damping="{damping:.6g}" elastic2d="none"/>
    <contact selfcollide="none" condim="{CONDIM}" priority="{PRIORITY}"
             friction="{obj.friction} {TORSIONAL_FRICTION} {ROLLING_FRICTION}"
             solref="{FLEX_SOLREF[0]} {FLEX_SOLREF[1]}" solimp="{" ".join(map(str, FLEX_SOLIMP))}"/>
    <pin id="{" ".join(map(str, pins))}"/>
  </flexcomp>
</body></worldbody></mujoco>"""
    child = mujoco.MjSpec.from_string(xml)
    frame = spec.worldbody.add_frame()
    frame.pos = np.asarray(pos, float)
    frame.quat = np.asarray(quat, float)
    body = frame.attach_body(child.body("body"), f"{name}/", "")
    # The cell knows an object by its body's name; the flex refers to its bodies by name too.
    old = body.name
    body.name = name
    flex = spec.flexes[-1]
    flex.nodebody = [name if b == old else b for b in flex.nodebody]
    flex.vertbody = [name if b == old else b for b in flex.vertbody]
    tc = None if raw is None else flex_texcoords(obj, raw[:2])
    if tc is not None:  # render only: the flex's physics does not read it
        uv, corner = tc
        flex.texcoord = uv.ravel().tolist()
        flex.elemtexcoord = corner.ravel().tolist()
        flex.material = _texture_material(spec, obj, name)
        flex.rgba = [1.0, 1.0, 1.0, 1.0]


def add_object(
    spec: mujoco.MjSpec,
    obj: ObjectSpec,
    name: str,
    pos: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    quat: Sequence[float] | np.ndarray = (1.0, 0.0, 0.0, 0.0),
) -> None:
    """Add ``obj`` to ``spec``'s world body as a free body called ``name``.

    ``pos`` (m) and ``quat`` (w, x, y, z) give the initial pose (also the
    free joint's reference, so ``qpos0`` puts it there).  Raises ValueError for
    a malformed part; names must be unique in the spec.
    """
    for p in obj.parts:
        _check_part(p, obj.name)
    if obj.material.deformable:
        _add_deformable(spec, obj, name, pos, quat)
        return
    vols = np.array([part_volume(p) for p in obj.parts])
    if not np.all(vols > 0):
        raise ValueError(f"object {obj.name!r}: a part has zero volume")
    masses = obj.mass * vols / vols.sum()
    has_visual = obj.visual_vertices is not None and obj.visual_faces is not None

    body = spec.worldbody.add_body()
    body.name = name
    body.pos = np.asarray(pos, float)
    body.quat = np.asarray(quat, float)
    fj = body.add_freejoint()
    fj.name = f"{name}/free"

    for i, (part, m) in enumerate(zip(obj.parts, masses)):
        g = body.add_geom()
        g.name = f"{name}/c{i}"
        g.type = _KIND_TO_GEOM[part.kind]
        if part.kind == "mesh":
            mesh = spec.add_mesh()
            mesh.name = f"{name}/m{i}"
            mesh.uservert = np.asarray(part.vertices, float).ravel().tolist()
            # The hull is what collides, so its inertia is the one to use.
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
            g.meshname = mesh.name
        else:
            size = np.zeros(3)
            size[: len(part.size)] = part.size[:3]
            g.size = size
            g.pos = np.asarray(part.pos, float)
            g.quat = np.asarray(part.quat, float)
        g.mass = float(m)
        g.friction = np.array([obj.friction, TORSIONAL_FRICTION, ROLLING_FRICTION])
        g.condim = CONDIM
        g.priority = PRIORITY
        g.solref = np.array(SOLREF)
        g.rgba = np.asarray(part.rgba if part.rgba is not None else obj.rgba, float)
        g.group = COLLISION_GROUP if has_visual else 0

    if has_visual:
        vmesh = spec.add_mesh()
        vmesh.name = f"{name}/visual"
        vmesh.uservert = np.asarray(obj.visual_vertices, float).ravel().tolist()
        vmesh.userface = np.asarray(obj.visual_faces, int).ravel().tolist()
        # A visual mesh may be open or non-manifold; a shell inertia never fails and its mass is 0 anyway.
        vmesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        vg = body.add_geom()
        vg.name = f"{name}/visual"
        vg.type = mujoco.mjtGeom.mjGEOM_MESH
        vg.meshname = vmesh.name
        vg.contype = 0
        vg.conaffinity = 0
        vg.group = VISUAL_GROUP
        vg.mass = 0.0
        vg.rgba = np.asarray(obj.rgba, float)
        if obj.texture is not None and obj.visual_uv is not None:
            _add_texture(spec, obj, name, vmesh, vg)


def _texture_material(spec: mujoco.MjSpec, obj: ObjectSpec, name: str) -> str:
    """Add ``obj``'s texture as a 2D texture + material (``name/tex``, ``name/mat``); the material's name."""
    assert obj.texture is not None
    h, w, rgb = _decode_texture(obj.texture)
    tex = spec.add_texture()
    tex.name = f"{name}/tex"
    tex.type = mujoco.mjtTexture.mjTEXTURE_2D
    tex.width, tex.height, tex.nchannel = w, h, 3
    tex.data = rgb
    mat = spec.add_material()
    mat.name = f"{name}/mat"
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    mat.rgba = [1.0, 1.0, 1.0, 1.0]
    return mat.name


def _add_texture(spec: mujoco.MjSpec, obj: ObjectSpec, name: str, vmesh, vgeom) -> None:
    """Give the visual geom ``obj``'s texture (a 2D texture + material ``name/tex``, ``name/mat``)."""
    mat = _texture_material(spec, obj, name)
    # Image rows run top to bottom, OBJ's v runs bottom to top.
    uv = np.asarray(obj.visual_uv, float) * [1.0, -1.0] + [0.0, 1.0]
    vmesh.usertexcoord = uv.ravel().tolist()
    vgeom.material = mat
    vgeom.rgba = np.array([0.5, 0.5, 0.5, 1.0])  # MuJoCo's default: the material's colour applies


_TEXTURES: dict[int, tuple[int, int, bytes]] = {}


def _decode_texture(data: bytes) -> tuple[int, int, bytes]:
    """(height, width, RGB bytes) of an encoded image; memoised (objects are added to many models)."""
    key = hash(data)
    hit = _TEXTURES.get(key)
    if hit is None:
        import cv2  # lazy: module doc

        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise ValueError("texture is not a readable image")
        hit = (img.shape[0], img.shape[1], np.ascontiguousarray(img[:, :, ::-1]).tobytes())
        if len(_TEXTURES) > 256:
            _TEXTURES.clear()
        _TEXTURES[key] = hit
    return hit
