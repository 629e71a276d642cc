"""household50: the 50 everyday objects of the benchmark (paper 5.3, 8.1, 8.2).

TEST ONLY.  These objects stand in for the paper's 50 "novel" household
objects; a network must never see them while training.  Every spec carries
``meta["test_only"] = True`` and :func:`simgrasp.objects.library.require_trainable`
refuses them (dataset tooling calls it); the procedural generator's names
(``proc_*``) are disjoint from these.

Geometry is defined here in code (dimensions of the real items, YCB-like
where a YCB object exists) and built ONCE by ``python -m
simgrasp.objects.build_household``, which decomposes the concave meshes (mugs,
bowls, cups, tape roll, banana) with CoACD and writes the set to
``assets/objects/household50/`` in the :mod:`simgrasp.objects.store` format.
:func:`load_household50` only reads those files: no decomposition at run time.

Friction is the sliding coefficient against the rubber finger pads, roughly:
cardboard and paper 0.5-0.6, painted tin 0.5, PET and PP 0.5, glazed ceramic
0.6, glass 0.35 (a slippery limit case), polished steel 0.4, wood 0.6, rubber
1.0-1.2, wet soap 0.25 (the slipperiest), fruit skin 0.5-0.7.

Materials (:mod:`simgrasp.objects.material`).  An object is simulated as a
deformable when the Franka Hand's force would deform it measurably: when
its squeeze stiffness across its width is below 7e4 N/m (1 mm of deformation
at the 70 N continuous force, the order of the contact solver's own
penetration).  By that rule, fixed before any trial was run:

======================  ==========  ==================================================
object                  material    why
======================  ==========  ==================================================
paper_cup               deformable  0.31 mm cup-stock wall (thin ring, ~140 N/m)
plastic_cup             deformable  0.44 mm polystyrene wall, from its mass (thin ring, ~310 N/m)
chips_can               deformable  spiral-wound paperboard tube, 1.5 mm wall (~37 kN/m)
sponge                  deformable  polyurethane foam, E 50 kPa (~2.4 kN/m)
egg                     brittle     rigid shell that cracks at 35 N (force-based fracture)
yogurt_cup              rigid       sealed and full: the contents carry the squeeze
cracker_box, tea_box    rigid       carton panels backed by their contents
fruit                   rigid       whole-fruit stiffness ~1e5 N/m: < 0.5 mm at 40 N
everything else         rigid       wood, ceramic, metal, glass, full bottles, solid plastic
======================  ==========  ==================================================

Fruit bruising is a contact-stress failure of the flesh, which a lumped flex
cannot represent; fruit is therefore rigid and never "damaged" here (a stated
limitation, not a measured fact).

Limit cases for the 8 cm Franka Hand: wide (coffee_can 7.9 cm, chips_can
lid 7.56 cm, sticky_notes and plastic_cup 7.6 cm, tuna_can and pocket_book
7.4 cm; the bowls, 12 and 15 cm, only by the rim), thin (ruler 3 mm, phone
7.8 mm, wrench 8 mm, spatula blade 3 mm), heavy (wine_bottle 1.3 kg,
dumbbell 1.0 kg), slippery (soap_bar 0.25, wine_bottle / glass_jar 0.35,
phone 0.4).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import trimesh

import simgrasp
from simgrasp.errors import SimgraspError
from simgrasp.objects import geometry as G
from simgrasp.objects import store
from simgrasp.objects.material import (
    DEFORMABLE,
    FOAM_RECOVERS,
    PAPERBOARD,
    POLYSTYRENE,
    RIGID_MATERIAL,
    SQUEEZE_DEPTH,
    Material,
    thin_ring,
)
from simgrasp.objects.mjcf import part_vertices
from simgrasp.objects.spec import ObjectSpec, Part

SET_NAME = "household50"

#: Decomposer passed to builders: watertight trimesh -> convex parts (CoACD at build time).
Decompose = Callable[..., list[Part]]


@dataclass(frozen=True)
class HouseholdDef:
    """Physical properties of one household object; ``build(decompose)`` makes its geometry."""

    name: str
    category: str
    mass: float
    friction: float
    rgba: tuple[float, float, float, float]
    build: Callable[[Decompose], tuple[list[Part], trimesh.Trimesh | None]]  # -> (parts, visual trimesh or None)
    note: str = ""
    material: Material = RIGID_MATERIAL


def _c(hex_rgb: str, a: float = 1.0) -> tuple[float, float, float, float]:
    h = hex_rgb.lstrip("#")
    return (int(h[0:2], 16) / 255, int(h[2:4], 16) / 255, int(h[4:6], 16) / 255, a)


def _box(lx, ly, lz, z0=0.0, x=0.0, y=0.0, rgba=None) -> Part:
    """Axis-aligned box of full extents lx, ly, lz whose bottom is at height z0."""
    return Part("box", size=(lx / 2, ly / 2, lz / 2), pos=(x, y, z0 + lz / 2), rgba=rgba)


def _cyl(r, h, z0=0.0, x=0.0, y=0.0, rgba=None) -> Part:
    """Upright cylinder of radius r and height h whose bottom is at z0."""
    return Part("cylinder", size=(r, h / 2), pos=(x, y, z0 + h / 2), rgba=rgba)


_QX = G.mat_to_quat(G.rotation("y", np.pi / 2))  # cylinder axis z -> x
_QY = G.mat_to_quat(G.rotation("x", np.pi / 2))  # cylinder axis z -> y


def _cyl_x(r, length, x=0.0, y=0.0, z=None, rgba=None) -> Part:
    """Cylinder lying along x, centred at (x, y), resting on z = 0 unless z is given."""
    return Part("cylinder", size=(r, length / 2), pos=(x, y, r if z is None else z), quat=_QX, rgba=rgba)


def _cyl_y(r, length, x=0.0, y=0.0, z=None, rgba=None) -> Part:
    return Part("cylinder", size=(r, length / 2), pos=(x, y, r if z is None else z), quat=_QY, rgba=rgba)


def _prims(*parts: Part):
    return lambda decompose: (list(parts), None)


def _lying(parts: list[Part]) -> list[Part]:
    """Parts built upright about z, laid on their side (z -> x) and lifted to rest on z = 0."""
    moved = [G.transform_part(p, G.rotation("y", np.pi / 2)) for p in parts]

    zmin = min(part_vertices(p)[:, 2].min() for p in moved)
    return [G.transform_part(p, np.eye(3), (0, 0, -zmin)) for p in moved]


# --------------------------------------------------------------------------- builders


def _revolved(*segments):
    """Solid of revolution from (profile, rgba) segments stacked bottom to top."""

    def build(decompose):
        parts = []
        for profile, rgba in segments:
            parts += G.revolve_parts(profile, rgba)
        return parts, None

    return build


def _hollow(profile, handle=None, sections=32):
    """Concave revolved shell (cup, bowl, ring), optionally with a tube handle; CoACD-decomposed."""

    def build(decompose):
        body = G.revolve_shell(profile, sections=sections)
        parts = decompose(body)
        meshes = [body]
        if handle is not None:
            h = G.tube(*handle)
            parts += decompose(h, max_convex_hull=6)
            meshes.append(h)
        return parts, trimesh.util.concatenate(meshes)

    return build


def _mug_handle(x_wall, z_lo, z_hi, reach, r_tube):
    """C-shaped handle in the xz-plane, its ends sunk 3 mm into the wall at x = x_wall."""
    a = np.linspace(-np.pi / 2, np.pi / 2, 13)
    zc, rz = (z_lo + z_hi) / 2, (z_hi - z_lo) / 2
    path = np.c_[x_wall - 0.003 + reach * np.cos(a), np.zeros_like(a), zc + rz * np.sin(a)]
    return path, r_tube, 12


def _banana(decompose):
    # Arc of radius 0.14 m spanning 80 degrees: 0.19 m chord, the curve of a medium banana.
    a = np.linspace(np.radians(-40), np.radians(40), 17)
    R = 0.14
    path = np.c_[R * np.sin(a), R * (np.cos(a) - np.cos(a).min()) - 0.02, np.zeros_like(a)]
    s = np.linspace(0, 1, len(a))
    radii = 0.018 * np.clip(np.sin(np.pi * s) ** 0.5, 0.25, 1.0)  # tapering ends
    mesh = G.tube(path, radii, n=14)
    mesh.apply_translation([0, 0, -mesh.bounds[0, 2]])
    return decompose(mesh, max_convex_hull=8), mesh


def _apple(decompose):
    z = np.linspace(0, 1, 11)
    r = 0.037 * np.sin(np.pi * (0.08 + 0.84 * z)) ** 0.7
    body = G.revolve_parts(np.c_[r, 0.072 * z])
    stem = _cyl(0.0025, 0.012, z0=0.066, rgba=_c("5a3d1e"))
    return [G.hull_part(np.concatenate([p.vertices for p in body]))] + [stem], None


def _egg_profile(length, diam, k=0.12, n=13):
    """Egg outline r(z) along its long axis: an ellipse skewed towards the blunt end."""
    z = np.linspace(-1, 1, n)
    r = diam / 2 * np.sqrt(np.clip(1 - z**2, 0, 1)) * (1 - k * z)
    r = r / r.max() * diam / 2
    return np.c_[r, (z + 1) * length / 2]


def _egg(decompose):
    body = G.revolve_parts(_egg_profile(0.057, 0.044))
    pts = np.concatenate([p.vertices for p in body])
    return _lying([G.hull_part(pts)]), None


def _lemon(decompose):
    z = np.linspace(-1, 1, 15)
    r = 0.0275 * np.sqrt(np.clip(1 - np.abs(z) ** 2.4, 0, 1))  # pointed ends
    prof = np.c_[r, (z + 1) * 0.034]
    prof[0, 0] = prof[-1, 0] = 0.0
    tips = [G.hull_part(np.concatenate([p.vertices for p in G.revolve_parts(prof)]))]
    return _lying(tips), None


def _pear(decompose):
    # Two lobes: a round bottom (r 3.1 cm) and a narrow neck (r 1.7 cm); r(z) has an
    # inflection, so revolve_parts splits it into convex pieces by itself.
    prof = [
        (0.0, 0.0),
        (0.022, 0.004),
        (0.030, 0.018),
        (0.031, 0.03),
        (0.027, 0.045),
        (0.019, 0.06),
        (0.017, 0.07),
        (0.016, 0.08),
        (0.010, 0.092),
        (0.0, 0.096),
    ]
    return G.revolve_parts(prof) + [_cyl(0.002, 0.012, z0=0.094, rgba=_c("5a3d1e"))], None


def _duck(decompose):
    orange = _c("ff7f11")  # the beak; the body keeps the spec's colour
    body_pts = G.ellipsoid_points((0.042, 0.034, 0.028), (0, 0, 0.028))
    body_pts[:, 2] = np.maximum(body_pts[:, 2], 0.006)  # flat base: a bath duck floats upright and stands
    body = G.hull_part(body_pts)
    tail = G.hull_part(G.ellipsoid_points((0.014, 0.014, 0.018), (-0.036, 0, 0.036)))
    head = G.hull_part(G.ellipsoid_points((0.022, 0.022, 0.021), (0.02, 0, 0.07)))
    beak = G.hull_part(G.ellipsoid_points((0.014, 0.011, 0.005), (0.045, 0, 0.066)), rgba=orange)
    return [body, tail, head, beak], None


def _toy_car(decompose):
    red, blue, black = _c("d7263d"), _c("6fa8dc"), _c("222222")
    parts = [_box(0.10, 0.042, 0.022, z0=0.010, rgba=red), _box(0.05, 0.038, 0.018, z0=0.032, x=-0.008, rgba=blue)]
    for x in (-0.032, 0.032):
        for y in (-0.022, 0.022):
            parts.append(_cyl_y(0.012, 0.01, x=x, y=y, rgba=black))
    return parts, None


def _duplo(decompose):
    green = _c("2e9e44")
    parts = [_box(0.0638, 0.0318, 0.0192)]
    for ix in (-1.5, -0.5, 0.5, 1.5):
        for iy in (-0.5, 0.5):
            parts.append(_cyl(0.0047, 0.0045, z0=0.0192, x=ix * 0.016, y=iy * 0.016, rgba=green))
    return parts, None


def _hex_prism_x(r, length, x, z, rgba=None):
    """Hexagonal prism with its axis along x, a flat face down (hex dumbbell ends)."""
    a = np.radians(30) + np.linspace(0, 2 * np.pi, 6, endpoint=False)
    hexa = np.c_[r * np.cos(a), r * np.sin(a)]  # (y, z) outline; flats at top and bottom
    pts = np.concatenate([np.c_[np.full(6, x + s * length / 2), hexa[:, 0], hexa[:, 1] + z] for s in (-1, 1)])
    return G.hull_part(pts, rgba=rgba)


def _dumbbell(decompose):
    r_end = 0.030
    z = r_end * np.cos(np.radians(30))  # flat face on the table
    grey, black = _c("8a8d91"), _c("1c1c1c")
    return [
        _hex_prism_x(r_end, 0.035, -0.0675, z, rgba=black),
        _hex_prism_x(r_end, 0.035, 0.0675, z, rgba=black),
        _cyl_x(0.014, 0.105, z=z, rgba=grey),
    ], None


def _marker(decompose):
    # Hexagonal barrel (most markers have flats, so they do not roll away) + round cap.
    a = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    r = 0.0085
    hexa = np.c_[r * np.cos(a + np.pi / 6), r * np.sin(a + np.pi / 6)]
    zc = r * np.cos(np.pi / 6)
    barrel = G.hull_part(
        np.concatenate([np.c_[np.full(6, x), hexa[:, 0], hexa[:, 1] + zc] for x in (-0.065, 0.035)]), rgba=_c("f2f2f2")
    )
    cap = _cyl_x(0.0092, 0.03, x=0.05, z=zc, rgba=_c("1f4fd1"))
    return [barrel, cap], None


def _battery(decompose):
    return [
        _cyl_x(0.00725, 0.0485, rgba=_c("1a1a1a")),
        _cyl_x(0.0026, 0.002, x=0.02525, z=0.00725, rgba=_c("c08a2a")),
    ], None


def _book(decompose):
    cover = _c("1d5fa8")
    return [
        _box(0.105, 0.074, 0.0015, rgba=cover),
        _box(0.102, 0.071, 0.017, z0=0.0015, x=0.0015, rgba=_c("f3ead2")),
        _box(0.105, 0.074, 0.0015, z0=0.0185, rgba=cover),
        _box(0.003, 0.074, 0.020, x=-0.051, rgba=cover),
    ], None


def _remote(decompose):
    body = G.hull_part(G.prism_points(G.rounded_rect(0.18, 0.05, 0.012), 0.0, 0.022), rgba=_c("2b2b2b"))
    power = _box(0.012, 0.012, 0.002, z0=0.022, x=0.07, rgba=_c("d62828"))
    pad = _box(0.05, 0.03, 0.002, z0=0.022, x=0.01, rgba=_c("9aa0a6"))
    return [body, power, pad], None


def _phone(decompose):
    body = G.hull_part(G.prism_points(G.rounded_rect(0.147, 0.0715, 0.009), 0.0, 0.0078), rgba=_c("30343a"))
    screen = _box(0.135, 0.064, 0.0004, z0=0.0078, rgba=_c("0b1a2e"))
    return [body, screen], None


def _soap(decompose):
    pts = G.ellipsoid_points((1, 1, 1), subdiv=3)
    e = 0.4  # superellipsoid exponent < 1: a bar with soft edges
    pts = np.sign(pts) * np.abs(pts) ** e * np.array([0.045, 0.03, 0.015]) + [0, 0, 0.015]
    return [G.hull_part(pts)], None


def _meat_can(decompose):
    body = G.hull_part(G.prism_points(G.rounded_rect(0.10, 0.055, 0.012), 0.0, 0.083), rgba=_c("2f5fb3"))
    lid = G.hull_part(G.prism_points(G.rounded_rect(0.094, 0.05, 0.011), 0.083, 0.086), rgba=_c("c9c9c9"))
    return [body, lid], None


def _shampoo(decompose):
    body = G.hull_part(G.prism_points(G.stadium(0.07, 0.04), 0.0, 0.165))
    shoulder = G.hull_part(np.concatenate([G.prism_points(G.stadium(0.07, 0.04), 0.165, 0.165), G.ring(0.013, 0.18)]))
    cap = _cyl(0.016, 0.022, z0=0.18, rgba=_c("ffffff"))
    return [body, shoulder, cap], None


def _spray(decompose):
    body = G.revolve_parts([(0.035, 0.0), (0.035, 0.15), (0.02, 0.17), (0.012, 0.18)], rgba=_c("7ec8e3"))
    neck = [_cyl(0.013, 0.02, z0=0.18, rgba=_c("ffffff"))]
    head = [
        _box(0.06, 0.025, 0.03, z0=0.2, x=0.01, rgba=_c("ffffff")),
        _box(0.012, 0.02, 0.04, z0=0.165, x=0.03, rgba=_c("f25f5c")),
    ]  # trigger
    return body + neck + head, None


def _hammer(decompose):
    wood, steel = _c("b07d48"), _c("5f6b73")
    handle = G.hull_part(G.prism_points(G.rounded_rect(0.25, 0.026, 0.008), 0.0, 0.02), rgba=wood)
    handle = G.transform_part(handle, np.eye(3), (-0.03, 0, 0.004))
    head = _box(0.028, 0.11, 0.028, x=0.105, y=0.012, rgba=steel)
    return [handle, head], None


def _screwdriver(decompose):
    return [
        _cyl_x(0.015, 0.10, x=-0.05, rgba=_c("e63946")),
        _cyl_x(0.0035, 0.10, x=0.05, z=0.015, rgba=_c("adb5bd")),
    ], None


def _spatula(decompose):
    black, steel = _c("202020"), _c("c0c6cc")
    return [_box(0.17, 0.022, 0.012, x=-0.07, rgba=black), _box(0.10, 0.07, 0.003, x=0.06, rgba=steel)], None


def _wrench(decompose):
    steel = _c("9ea7ad")
    bar = _box(0.16, 0.018, 0.008, rgba=steel)
    jaws = [_box(0.02, 0.010, 0.008, x=0.09, y=s * 0.012, rgba=steel) for s in (-1, 1)]
    ring = _cyl(0.016, 0.008, x=-0.085, rgba=steel)
    return [bar, *jaws, ring], None


def _spoon(decompose):
    wood = _c("d9a86c")
    bowl = G.hull_part(G.ellipsoid_points((0.03, 0.022, 0.007), (0.085, 0, 0.007)), rgba=wood)
    handle = G.hull_part(G.prism_points(G.rounded_rect(0.22, 0.014, 0.005), 0.0, 0.009), rgba=wood)
    return [bowl, G.transform_part(handle, np.eye(3), (-0.045, 0, 0.0))], None


def _sponge(decompose):
    return [_box(0.11, 0.07, 0.022, rgba=_c("ffd83d")), _box(0.11, 0.07, 0.008, z0=0.022, rgba=_c("2d8a3e"))], None


def _eraser(decompose):
    return [_box(0.06, 0.022, 0.012, rgba=_c("f7f3ee")), _box(0.03, 0.0225, 0.0125, x=0.01, rgba=_c("1e88e5"))], None


# --------------------------------------------------------------------------- materials
#: Outer (r, z) profiles of the revolved cups (m): base, rim and the 2 mm sim wall back down.
PAPER_CUP_PROFILE = [(0.0, 0.0), (0.025, 0.0), (0.036, 0.076), (0.034, 0.076), (0.023, 0.003), (0.0, 0.003)]
PLASTIC_CUP_PROFILE = [(0.0, 0.0), (0.027, 0.0), (0.038, 0.095), (0.036, 0.095), (0.025, 0.003), (0.0, 0.003)]
#: Cup stock (uncoated cup paperboard): 170-210 g/m^2 at 277-363 um (ISO 534); the middle grade.
CUPSTOCK_CALIPER = 309e-6
CUPSTOCK_SOURCE = (
    "Salon Paper, Cupstock paper technical specifications (2026): 170, 180, 190, 200, 210 g/m^2 at "
    "277, 288, 309, 340, 363 um (ISO 534); the middle grade, 190 g/m^2 at 0.309 mm"
)
#: General-purpose polystyrene: 1.04-1.06 g/cm^3 (Callister & Rethwisch, Materials Science and
#: Engineering, 9th ed., appendix B: 1.05).
PS_DENSITY = 1050.0
#: The YCB chips can (Calli et al. 2015: 75 x 250 mm): its tube, below an 8 mm lid.
CHIPS_RADIUS, CHIPS_HEIGHT, CHIPS_WALL = 0.0375, 0.245, 1.5e-3


def _cup_card(
    profile, solid, wall: float | None, note: str, mass: float | None = None, density: float | None = None
) -> Material:
    """A revolved cup's card from what the pads touch: the body's radius under the pads (its shell, sectioned
    as :func:`simgrasp.objects.geometry.squeeze_width` sections the stored cup) and a wall from a specification
    (``wall``) or from ``mass`` over ``density`` and the wall's area, with the arithmetic in the source."""
    shell = G.revolve_shell(profile)  # the visual mesh _hollow makes of the same profile
    r_out = 0.5 * G.body_width_under_pads(np.asarray(shell.vertices), np.asarray(shell.faces))
    (_, _), (r_base, _), (r_rim, height) = profile[:3]
    how = note
    if wall is None:
        if mass is None or density is None:
            raise ValueError("a cup card needs a wall thickness, or a mass and a density")
        area = np.pi * (r_base + r_rim) * float(np.hypot(height, r_rim - r_base)) + np.pi * r_base**2
        wall = mass / (density * area)
        how = (
            f"wall t = m / (rho A) = {mass * 1e3:g} g / ({density:g} kg/m^3 x {area * 1e4:.1f} cm^2 of frustum wall "
            f"and base) = {wall * 1e3:.2f} mm"
        )
    radius = r_out - 0.5 * wall  # Roark's R is the wall's mean radius
    return thin_ring(
        solid,
        wall,
        radius,
        height,
        note=f"body outer radius {r_out * 1e3:.2f} mm at {SQUEEZE_DEPTH * 1e3:g} mm below the rim (under the pads); "
        f"{how}; mean radius R = {radius * 1e3:.2f} mm",
    )


#: Polyurethane kitchen sponge: flexible PU foams of 25-40 kg/m3 have E 20-100 kPa; elastomeric
#: foams recover fully up to the end of their stress plateau, at ~0.6 strain (densification).
SPONGE_YOUNG = 50e3
SPONGE_SOURCE = (
    "Gibson & Ashby, Cellular Solids, 2nd ed. (1997), ch. 5: flexible polyurethane foam "
    "E 0.02-0.1 MPa, elastic collapse plateau to densification at ~0.6 strain"
)
MATERIALS = {
    "paper_cup": _cup_card(
        PAPER_CUP_PROFILE,
        PAPERBOARD,
        CUPSTOCK_CALIPER,
        f"wall from the specification: {CUPSTOCK_SOURCE} (the set's 12 g over this cup's wall would give 1.0 mm "
        "of board, no cup stock: its mass is not a paper cup's)",
    ),
    "plastic_cup": _cup_card(PLASTIC_CUP_PROFILE, POLYSTYRENE, None, "", mass=0.010, density=PS_DENSITY),
    "chips_can": thin_ring(
        PAPERBOARD,
        CHIPS_WALL,
        CHIPS_RADIUS - 0.5 * CHIPS_WALL,
        CHIPS_HEIGHT,
        note=f"spiral-wound composite can wall, 1-2 mm ({CHIPS_WALL * 1e3:g} mm assumed: no specification found); "
        f"body outer radius {CHIPS_RADIUS * 1e3:g} mm under the pads (the tube, below its lid), "
        f"mean radius R = {CHIPS_RADIUS * 1e3:g} - {CHIPS_WALL * 1e3:g} / 2 mm; load band the tube's {CHIPS_HEIGHT * 1e3:g} mm",
    ),
    # squeezed across its 70 mm width: k = E (110 mm x 30 mm) / 70 mm
    "sponge": Material(
        DEFORMABLE,
        "polyurethane foam",
        SPONGE_YOUNG * 0.110 * 0.030 / 0.070,
        None,
        0.5,
        None,
        SPONGE_SOURCE + f"; k = E A / W across the 70 mm width; {FOAM_RECOVERS}",
        recovers=True,
    ),
    "egg": Material(
        name="eggshell",
        crack_force=35.0,
        source=(
            "Nedomova, Trnka, Buchar et al. (2009), hen's eggshell strength under quasi-static "
            "compression: rupture force 30-40 N; the shell is rigid until it cracks"
        ),
    ),
}


# --------------------------------------------------------------------------- the set

_WHITE, _RED = _c("f5f5f5"), _c("c8102e")

_GEOMETRY: tuple[HouseholdDef, ...] = (
    # --- rigid boxes (cardboard / tin)
    HouseholdDef(
        "cracker_box",
        "box",
        0.411,
        0.55,
        _c("d62828"),
        _prims(_box(0.16, 0.06, 0.21)),
        "YCB 003 cracker box, stands upright",
    ),
    HouseholdDef("sugar_box", "box", 0.514, 0.55, _c("f4e285"), _prims(_box(0.09, 0.045, 0.175)), "YCB 004"),
    HouseholdDef("tea_box", "box", 0.10, 0.55, _c("3a7d44"), _prims(_box(0.14, 0.07, 0.065)), "lying flat"),
    HouseholdDef("meat_can", "box", 0.37, 0.5, _c("2f5fb3"), _meat_can, "YCB 010 potted meat can"),
    # --- cans
    HouseholdDef(
        "soup_can",
        "can",
        0.349,
        0.5,
        _c("b22222"),
        _prims(
            _cyl(0.0335, 0.096, z0=0.003),
            _cyl(0.032, 0.003, rgba=_c("b8b8b8")),
            _cyl(0.032, 0.003, z0=0.099, rgba=_c("b8b8b8")),
        ),
        "YCB 005 tomato soup can",
    ),
    HouseholdDef(
        "tuna_can",
        "can",
        0.12,
        0.5,
        _c("e9c46a"),
        _prims(_cyl(0.037, 0.033)),
        "small 80 g tuna can: 7.4 cm wide and 3.3 cm tall, low and near the width limit",
    ),
    HouseholdDef(
        "soda_can",
        "can",
        0.37,
        0.45,
        _c("1565c0"),
        _revolved(([(0.026, 0.0), (0.033, 0.008), (0.033, 0.105), (0.027, 0.119), (0.027, 0.122)], None)),
        "330 ml can, full",
    ),
    HouseholdDef(
        "coffee_can",
        "can",
        0.40,
        0.5,
        _c("5d4037"),
        _prims(_cyl(0.0381, 0.104), _cyl(0.0383, 0.009, z0=0.104, rgba=_c("ff8f00"))),
        "standard 300 x 407 can (76.2 x 112.7 mm, e.g. 11-13 oz ground coffee) with a plastic lid; "
        "was 79.2 mm, wider than the 80 mm hand can grasp with any margin",
    ),
    HouseholdDef(
        "chips_can",
        "can",
        0.205,
        0.5,
        _c("e63946"),
        _prims(_cyl(CHIPS_RADIUS, CHIPS_HEIGHT), _cyl(0.0378, 0.008, z0=CHIPS_HEIGHT, rgba=_c("f1faee"))),
        "YCB 001 chips can",
    ),
    # --- bottles and jars
    HouseholdDef(
        "water_bottle",
        "bottle",
        0.52,
        0.5,
        _c("a8dadc", 0.9),
        _revolved(
            ([(0.032, 0.0), (0.032, 0.16), (0.022, 0.18), (0.014, 0.195), (0.014, 0.2)], None),
            ([(0.015, 0.2), (0.015, 0.215)], _WHITE),
        ),
        "500 ml PET, full",
    ),
    HouseholdDef(
        "wine_bottle",
        "bottle",
        1.30,
        0.35,
        _c("1b4332"),
        _revolved(
            ([(0.038, 0.0), (0.038, 0.20), (0.030, 0.225), (0.016, 0.245), (0.015, 0.27)], None),
            ([(0.0155, 0.27), (0.0155, 0.30)], _c("9b2226")),
        ),
        "750 ml glass, full: heavy + slippery limit case",
    ),
    HouseholdDef(
        "ketchup_bottle",
        "bottle",
        0.45,
        0.5,
        _c("c1121f"),
        _revolved(
            ([(0.026, 0.0), (0.03, 0.03), (0.03, 0.13), (0.022, 0.16), (0.017, 0.17)], None),
            ([(0.019, 0.17), (0.019, 0.19), (0.008, 0.2)], _WHITE),
        ),
        "squeeze bottle",
    ),
    HouseholdDef("shampoo_bottle", "bottle", 0.35, 0.45, _c("7b2cbf"), _shampoo, "flat oval bottle"),
    HouseholdDef("spray_bottle", "bottle", 0.45, 0.5, _c("7ec8e3"), _spray, "cleaner spray with trigger"),
    HouseholdDef(
        "pill_bottle",
        "bottle",
        0.045,
        0.5,
        _c("f48c06", 0.9),
        _prims(_cyl(0.02, 0.062), _cyl(0.0215, 0.016, z0=0.062, rgba=_WHITE)),
        "small pill bottle",
    ),
    HouseholdDef(
        "glass_jar",
        "bottle",
        0.40,
        0.35,
        _c("e85d04", 0.95),
        _revolved(
            ([(0.036, 0.0), (0.036, 0.085), (0.031, 0.095), (0.031, 0.1)], None),
            ([(0.033, 0.1), (0.033, 0.112)], _c("d4af37")),
        ),
        "jam jar with metal lid: slippery",
    ),
    # --- mugs and bowls (concave: CoACD)
    HouseholdDef(
        "mug",
        "mug",
        0.35,
        0.6,
        _c("2a6f97"),
        _hollow(
            [(0.0, 0.0), (0.041, 0.0), (0.041, 0.095), (0.036, 0.095), (0.036, 0.008), (0.0, 0.008)],
            handle=_mug_handle(0.041, 0.02, 0.08, 0.026, 0.006),
        ),
        "ceramic mug with handle",
    ),
    HouseholdDef(
        "espresso_cup",
        "mug",
        0.11,
        0.6,
        _WHITE,
        _hollow(
            [(0.0, 0.0), (0.025, 0.0), (0.03, 0.058), (0.026, 0.058), (0.022, 0.006), (0.0, 0.006)],
            handle=_mug_handle(0.028, 0.018, 0.048, 0.017, 0.004),
        ),
        "small ceramic cup",
    ),
    HouseholdDef(
        "bowl",
        "bowl",
        0.30,
        0.6,
        _c("e76f51"),
        _hollow(
            [
                (0.0, 0.0),
                (0.035, 0.0),
                (0.055, 0.012),
                (0.068, 0.03),
                (0.075, 0.055),
                (0.071, 0.055),
                (0.064, 0.032),
                (0.051, 0.016),
                (0.032, 0.006),
                (0.0, 0.006),
            ]
        ),
        "15 cm ceramic bowl, too wide to grasp across: grasp the rim",
    ),
    HouseholdDef(
        "small_bowl",
        "bowl",
        0.06,
        0.5,
        _c("90be6d"),
        _hollow(
            [
                (0.0, 0.0),
                (0.03, 0.0),
                (0.05, 0.02),
                (0.06, 0.045),
                (0.057, 0.045),
                (0.047, 0.021),
                (0.028, 0.003),
                (0.0, 0.003),
            ]
        ),
        "12 cm plastic bowl",
    ),
    # --- thin-walled cups (fragile)
    HouseholdDef(
        "paper_cup",
        "cup",
        0.012,
        0.6,
        _c("f1e3d3"),
        _hollow(PAPER_CUP_PROFILE),
        "6 oz paper cup, 7.2 cm rim (sim wall 2 mm; real 0.4 mm)",
    ),
    HouseholdDef(
        "plastic_cup",
        "cup",
        0.010,
        0.5,
        _c("d90429"),
        _hollow(PLASTIC_CUP_PROFILE),
        "9 oz clear plastic cup, 7.6 cm rim: fragile and at the width limit",
    ),
    HouseholdDef(
        "yogurt_cup",
        "cup",
        0.13,
        0.5,
        _c("fdf0d5"),
        _revolved(([(0.029, 0.0), (0.035, 0.072)], None), ([(0.036, 0.072), (0.036, 0.074)], _c("c0c0c0"))),
        "sealed 125 g yogurt, foil lid",
    ),
    # --- small items
    HouseholdDef("die", "small", 0.006, 0.5, _c("e5383b"), _prims(_box(0.016, 0.016, 0.016)), "16 mm die"),
    HouseholdDef("marker", "small", 0.016, 0.5, _c("1f4fd1"), _marker, "whiteboard marker, lying"),
    HouseholdDef("battery_aa", "small", 0.023, 0.5, _c("1a1a1a"), _battery, "AA cell, lying"),
    HouseholdDef("eraser", "small", 0.020, 1.0, _c("f7f3ee"), _eraser, "rubber eraser with sleeve"),
    HouseholdDef(
        "sticky_notes", "small", 0.06, 0.55, _c("fcf300"), _prims(_box(0.076, 0.076, 0.015)), "76 mm pad: wide limit"
    ),
    HouseholdDef(
        "tape_roll",
        "small",
        0.05,
        0.7,
        _c("f6e7c1"),
        _hollow([(0.024, 0.0), (0.036, 0.0), (0.036, 0.025), (0.024, 0.025)], sections=28),
        "masking tape roll, lying flat (a ring: concave)",
    ),
    HouseholdDef("soap_bar", "small", 0.11, 0.25, _c("ffafcc"), _soap, "wet soap: slipperiest object"),
    # --- flat items
    HouseholdDef(
        "pocket_book",
        "flat",
        0.12,
        0.55,
        _c("1d5fa8"),
        _book,
        "A7 pocket book lying flat, 7.4 cm wide: flat and at the width limit",
    ),
    HouseholdDef("phone", "flat", 0.17, 0.4, _c("30343a"), _phone, "smartphone: thin (7.8 mm) and slippery"),
    HouseholdDef("remote", "flat", 0.12, 0.6, _c("2b2b2b"), _remote, "TV remote"),
    HouseholdDef("sponge", "flat", 0.015, 1.2, _c("ffd83d"), _sponge, "kitchen sponge with scrub layer"),
    HouseholdDef(
        "ruler", "flat", 0.02, 0.5, _c("e9ecef"), _prims(_box(0.30, 0.03, 0.003)), "30 cm ruler: 3 mm, thin limit"
    ),
    # --- fruit
    HouseholdDef("banana", "fruit", 0.12, 0.6, _c("ffe135"), _banana, "curved, CoACD-decomposed"),
    HouseholdDef("apple", "fruit", 0.20, 0.5, _c("c1272d"), _apple, "7.4 cm apple"),
    HouseholdDef("lemon", "fruit", 0.11, 0.6, _c("fff44f"), _lemon, "lying on its side"),
    HouseholdDef("egg", "fruit", 0.06, 0.5, _c("f3e5ab"), _egg, "hen's egg, lying: fragile"),
    HouseholdDef("pear", "fruit", 0.18, 0.6, _c("a7c957"), _pear, "upright pear, two lobes"),
    # --- tools
    HouseholdDef("hammer", "tool", 0.45, 0.6, _c("b07d48"), _hammer, "claw hammer lying on its side"),
    HouseholdDef("screwdriver", "tool", 0.08, 0.6, _c("e63946"), _screwdriver, "flat screwdriver"),
    HouseholdDef("spatula", "tool", 0.06, 0.5, _c("202020"), _spatula, "turner: 3 mm blade, thin limit"),
    HouseholdDef("wrench", "tool", 0.15, 0.4, _c("9ea7ad"), _wrench, "open-end wrench: flat and slippery"),
    HouseholdDef("wooden_spoon", "tool", 0.04, 0.6, _c("d9a86c"), _spoon, "wooden cooking spoon"),
    # --- toys and sport
    HouseholdDef("rubber_duck", "toy", 0.04, 1.0, _c("ffd21f"), _duck, "bath duck"),
    HouseholdDef("duplo_brick", "toy", 0.009, 0.6, _c("2e9e44"), _duplo, "2x4 DUPLO brick"),
    HouseholdDef("toy_car", "toy", 0.08, 0.8, _c("d7263d"), _toy_car, "die-cast style car"),
    HouseholdDef(
        "tennis_ball",
        "toy",
        0.058,
        0.9,
        _c("d4e157"),
        _prims(Part("sphere", size=(0.0335,), pos=(0, 0, 0.0335))),
        "felt ball, rolls",
    ),
    HouseholdDef("dumbbell", "toy", 1.0, 0.7, _c("1c1c1c"), _dumbbell, "1 kg hex dumbbell: heavy limit"),
)

#: The set: geometry above, materials from MATERIALS (rigid where none is given).
DEFS: tuple[HouseholdDef, ...] = tuple(replace(d, material=MATERIALS.get(d.name, d.material)) for d in _GEOMETRY)
NAMES: tuple[str, ...] = tuple(d.name for d in DEFS)
assert len(NAMES) == 50 and len(set(NAMES)) == 50, "household50 must hold 50 distinct objects"


def build(d: HouseholdDef, decompose: Decompose) -> ObjectSpec:
    """Build one object from its definition (``decompose`` is only called for concave meshes)."""
    parts, visual = d.build(decompose)
    spec = ObjectSpec(
        name=d.name,
        parts=parts,
        mass=d.mass,
        friction=d.friction,
        material=d.material,
        rgba=d.rgba,
        category=d.category,
        visual_vertices=None if visual is None else np.asarray(visual.vertices, float),
        visual_faces=None if visual is None else np.asarray(visual.faces, int),
        meta={"set": SET_NAME, "test_only": True, "note": d.note},
    )
    return G.recentre(spec)


def asset_dir():
    return simgrasp.ASSETS / "objects" / SET_NAME


@lru_cache(maxsize=1)
def _load_cached() -> tuple[ObjectSpec, ...]:
    objs = store.load_folder(asset_dir())
    names = tuple(o.name for o in objs)
    if set(names) != set(NAMES):
        raise SimgraspError(f"{asset_dir()} is out of date (run python -m simgrasp.objects.build_household)")
    order = {n: i for i, n in enumerate(NAMES)}
    return tuple(sorted(objs, key=lambda o: order[o.name]))


def load_household50() -> list[ObjectSpec]:
    """The 50 test objects, read from the shipped assets (no CoACD).  Fresh copies each call."""

    return [copy.deepcopy(o) for o in _load_cached()]
