#!/usr/bin/env python3
"""Generates the canonical scenes in scenes/*.json (format: docs/scene-format.md).

    tools/dev/gen_scenes.py            rewrite every scene
    tools/dev/gen_scenes.py --check    exit 1 if a checked-in scene differs from what this script makes
    tools/dev/gen_scenes.py --out DIR  write into DIR instead of scenes/

The scenes are checked in; this script is how they were made, so that a change to one (or a
finer mesh) is a reviewed edit here, not a hand edit of thousands of numbers. Only the Python
standard library is used. Every planar element is checked here against the loader's own
degeneracy rule, and every light's facing is asserted, so a geometry slip fails here first.
"""
import argparse
import math
import os
import sys

FORMAT = "penumbra-scene/1"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# ---- small vector helpers -------------------------------------------------------------------


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def scale(a, s):
    return [x * s for x in a]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def norm(a):
    return math.sqrt(dot(a, a))


def rnd(x, nd=10):
    """Rounded so the JSON text is short and the loader reads back exactly these doubles."""
    v = round(float(x), nd)
    return 0.0 if v == 0 else v


def rv(v, nd=10):
    return [rnd(x, nd) for x in v]


def check_span(a, b, longest2, what):
    """The loader's degeneracy rule (src/scene/scene_json.h): |a x b| > 1e-12 longest^2 and >= 1e-24."""
    twice_area = norm(cross(a, b))
    assert twice_area > 1e-12 * longest2 and twice_area >= 1e-24, what


def check_triangle(p0, p1, p2, what):
    a, b, e = sub(p1, p0), sub(p2, p0), sub(p2, p1)
    check_span(a, b, max(dot(a, a), dot(b, b), dot(e, e)), what)


# ---- scene pieces ---------------------------------------------------------------------------

RENDER = {"spp": 4, "shadow_rays": 16, "light_sampling": "area", "pattern": "stratified",
          "pixel_sampling": "center", "seed": 1}


def parallelogram(origin, edge1, edge2, facing=None, **extra):
    o, a, b = rv(origin), rv(edge1), rv(edge2)
    check_span(a, b, max(dot(a, a), dot(b, b)), "parallelogram")
    if facing is not None:
        assert dot(cross(a, b), facing) > 0, "parallelogram faces the wrong way"
    d = {"type": "parallelogram", "origin": o, "edge1": a, "edge2": b}
    d.update(extra)
    return d


def triangle(v0, v1, v2, facing=None, **extra):
    vs = [rv(v0), rv(v1), rv(v2)]
    check_triangle(*vs, "triangle")
    if facing is not None:
        assert dot(cross(sub(vs[1], vs[0]), sub(vs[2], vs[0])), facing) > 0, "triangle facing"
    d = {"type": "triangle", "vertices": vs}
    d.update(extra)
    return d


def mesh(positions, indices, nd=10, **extra):
    pos = [rv(p, nd) for p in positions]
    for t in indices:
        check_triangle(pos[t[0]], pos[t[1]], pos[t[2]], "mesh triangle %r" % (t,))
    d = {"type": "mesh", "positions": pos, "indices": [list(t) for t in indices]}
    d.update(extra)
    return d


def square_down(center, sx, sy, **extra):
    """An axis-aligned rectangle facing -z (edge1 along y, edge2 along x)."""
    o = [center[0] - sx / 2, center[1] - sy / 2, center[2]]
    return parallelogram(o, [0, sy, 0], [sx, 0, 0], facing=[0, 0, -1], **extra)


def ground(cx, cy, sx, sy, material="ground"):
    return parallelogram([cx - sx / 2, cy - sy / 2, 0], [sx, 0, 0], [0, sy, 0], facing=[0, 0, 1],
                         material=material)


def top_down(cx, cy, w, h):
    return {"type": "orthographic", "eye": rv([cx, cy, 10]), "look_at": rv([cx, cy, 0]),
            "up": [0, 1, 0], "width": rnd(w), "height": rnd(h)}


def scene(purpose, camera, materials, shapes, lights, film=128, render=None, notes=None):
    d = {"format": FORMAT, "purpose": purpose}
    if notes:
        d["notes"] = notes
    d.update({"camera": camera, "film": {"width": film, "height": film},
              "materials": materials, "shapes": shapes, "lights": lights,
              "render": dict(render or RENDER)})
    return d


GREY = {"ground": {"albedo": [0.5, 0.5, 0.5]}, "occluder": {"albedo": [0.5, 0.5, 0.5]}}
HIDE = {"visible_to_camera": False}

# ---- the canonical scenes -------------------------------------------------------------------

# The soft-shadow occluder's centre: near (0.25, 0) but off every dyadic grid, so no shadow edge
# lies exactly on a sample ray.
OCC_C = [0.2371, 0.0137, 1.0]


def soft_shadow_occluder():
    return occluder_square(OCC_C, 0.5)


def occluder_square(c, side):
    """Occluder square (facing +z: it is seen from below by the receiver's shadow rays)."""
    return parallelogram([c[0] - side / 2, c[1] - side / 2, c[2]], [side, 0, 0], [0, side, 0],
                         facing=[0, 0, 1], material="occluder", **HIDE)


def soft_light():
    return square_down([0, 0, 2], 1, 1, radiance=[20, 20, 20], **HIDE)


def soft_shadow():
    return scene(
        "The lecture's soft shadow: square light (side 1, height 2, radiance 20) over a 4x4 "
        "ground (albedo 0.5), square occluder (side 0.5) at height 1 centred at (0.2371, 0.0137); "
        "top-down orthographic view of [-2,2]^2 shows umbra and penumbra.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), soft_shadow_occluder()], [soft_light()])


def disk_triangle():
    tri = triangle([-0.1873, -0.2291, 1.0], [0.3419, -0.0617, 1.0], [0.0523, 0.3307, 1.0],
                   facing=[0, 0, 1], material="occluder", **HIDE)
    disk = {"type": "disk", "center": [0, 0, 2], "normal": [0, 0, -1], "radius": 0.5,
            "radiance": [20, 20, 20], "visible_to_camera": False}
    return scene(
        "Disk light (radius 0.5, height 2, facing down) with a triangular occluder at height 1: "
        "curved penumbra boundaries from a circular source, straight occluder edges.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), tri], [disk])


def triangle_square():
    light = triangle([-0.55, -0.45, 2.0], [0.05, 0.65, 2.0], [0.6, -0.35, 2.0], facing=[0, 0, -1],
                     radiance=[25, 25, 25], **HIDE)
    th, s, c = 0.3, 0.45, [-0.1613, 0.0929, 1.0]
    e1 = [s * math.cos(th), s * math.sin(th), 0]
    e2 = [-s * math.sin(th), s * math.cos(th), 0]
    occ = parallelogram(sub(c, scale(add(e1, e2), 0.5)), e1, e2, facing=[0, 0, 1],
                        material="occluder", **HIDE)
    return scene(
        "Triangle light (height 2, facing down) with a square occluder rotated by 0.3 rad at "
        "height 1: penumbra of a source with no symmetry, occluder edges skew to the light's.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), occ], [light])


def sphere_horizon():
    sph = {"type": "sphere", "center": [0, 0, 0.3], "radius": 0.5, "radiance": [4, 4, 4],
           "visible_to_camera": False}
    # The sphere dips below z = 0 (centre height 0.3 < radius 0.5), so from every point of the
    # ground plane part of it is below the horizon; the ground starts at x = 0.45, clear of the
    # sphere's footprint (the circle of radius 0.4 at the origin).
    g = parallelogram([0.45, -2.5, 0], [4.5, 0, 0], [0, 5, 0], facing=[0, 0, 1], material="ground")
    return scene(
        "Unoccluded sphere light (radius 0.5, centre 0.3 above the ground plane) beside the viewed "
        "ground [0.5,4.5]x[-2,2]: every receiver sees the sphere partly below its horizon.",
        top_down(2.5, 0, 4, 4), {"ground": {"albedo": [0.5, 0.5, 0.5]}}, [g], [sph])


def two_lights():
    big = square_down([-0.55, 0.35, 2.1], 1.2, 0.8, radiance=[14, 10, 6], **HIDE)
    pos = [1.1373, -0.8119, 1.4]
    n = sub([0.3, -0.2, 0.0], pos)
    n = rv(scale(n, 1 / norm(n)), 6)
    small = {"type": "disk", "center": pos, "normal": n, "radius": 0.15,
             "radiance": [25, 45, 140], "visible_to_camera": False}
    occ = parallelogram([-0.3317, -0.2143, 0.8], [0.62, 0.11, 0], [-0.09, 0.41, 0.05],
                        facing=[0, 0, 1], material="occluder", **HIDE)
    return scene(
        "Two lights of different size, colour and power (a large dim warm rectangle, a small "
        "bright blue tilted disk) and one occluder: light selection by power, coloured penumbrae.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), occ], [big, small],
        render=dict(RENDER, light_selection="power"))


def large_light_near():
    # A 3x3 light hinged at y = 1, z = -0.3 and tilted 60 degrees over the ground: it crosses the
    # plane z = 0 at y = 0.827, just beyond the ground's edge at y = 0.75, and faces the ground.
    t = math.radians(60)
    light = parallelogram([-1.5, 1.0, -0.3], [3, 0, 0], [0, -3 * math.cos(t), 3 * math.sin(t)],
                          facing=[0, -1, -1], radiance=[2, 2, 2], **HIDE)
    g = parallelogram([-1.6, -2.4, 0], [3.2, 0, 0], [0, 3.15, 0], facing=[0, 0, 1],
                      material="ground")
    return scene(
        "A large (3x3) light tilted 60 degrees close to the receiver, its lower edge below the "
        "ground plane beside the viewed area: every receiver clips the light at its horizon.",
        top_down(0, -0.8, 3, 3), {"ground": {"albedo": [0.5, 0.5, 0.5]}}, [g], [light])


def cornell_box():
    # Published data (Cornell Program of Computer Graphics, "Cornell Box Data"), mm, y up.
    def m(p):  # their (x, y, z) -> ours (556 - x, z, y): a rotation plus a shift, no mirror
        return [556.0 - p[0], p[2], p[1]]

    inside = [278.0, 280.0, 274.0]
    floor = [[552.8, 0, 0], [0, 0, 0], [0, 0, 559.2], [549.6, 0, 559.2]]
    ceiling = [[556, 548.8, 0], [556, 548.8, 559.2], [0, 548.8, 559.2], [0, 548.8, 0]]
    back = [[549.6, 0, 559.2], [0, 0, 559.2], [0, 548.8, 559.2], [556, 548.8, 559.2]]
    right = [[0, 0, 559.2], [0, 0, 0], [0, 548.8, 0], [0, 548.8, 559.2]]
    left = [[552.8, 0, 0], [549.6, 0, 559.2], [556, 548.8, 559.2], [556, 548.8, 0]]
    short_top = [[130, 165, 65], [82, 165, 225], [240, 165, 272], [290, 165, 114]]
    tall_top = [[423, 330, 247], [265, 330, 296], [314, 330, 456], [472, 330, 406]]
    light = [[343, 548.7, 227], [343, 548.7, 332], [213, 548.7, 332], [213, 548.7, 227]]

    def quad_mesh(q, towards, material):
        """Two triangles, wound so the front faces the point `towards`."""
        p = [m(v) for v in q]
        tris = [(0, 1, 2), (0, 2, 3)]
        cen = scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25)
        nrm = cross(sub(p[1], p[0]), sub(p[2], p[0]))
        if dot(nrm, sub(towards, cen)) < 0:
            tris = [(0, 2, 1), (0, 3, 2)]
        return mesh(p, tris, material=material)

    def quad_parallelogram(q, towards, material=None, **extra):
        p = [m(v) for v in q]
        a, b = sub(p[1], p[0]), sub(p[3], p[0])
        assert max(abs(x) for x in sub(add(p[0], add(a, b)), p[2])) < 1e-9, "not a parallelogram"
        cen = scale(add(p[0], p[2]), 0.5)
        if dot(cross(a, b), sub(towards, cen)) < 0:
            a, b = b, a
        if material:
            extra["material"] = material
        return parallelogram(p[0], a, b, **extra)

    def block(top, material):
        """A block standing on the floor: its top and four sides, fronts facing outwards."""
        top_m = [m(v) for v in top]
        bot_m = [[v[0], v[1], 0.0] for v in top_m]
        pos = top_m + bot_m
        cen = scale([sum(v[i] for v in pos) for i in range(3)], 1 / 8)
        faces = [(0, 1, 2, 3)] + [(i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i) for i in range(4)]
        tris = []
        for f in faces:
            for t in ((f[0], f[1], f[2]), (f[0], f[2], f[3])):
                nrm = cross(sub(pos[t[1]], pos[t[0]]), sub(pos[t[2]], pos[t[0]]))
                if dot(nrm, sub(pos[t[0]], cen)) < 0:
                    t = (t[0], t[2], t[1])
                tris.append(t)
        return mesh(pos, tris, material=material)

    shapes = [
        quad_mesh(floor, inside, "white"),
        quad_parallelogram(ceiling, inside, "white"),
        quad_mesh(back, inside, "white"),
        quad_parallelogram(right, inside, "green"),
        quad_mesh(left, inside, "red"),
        block(short_top, "white"),
        block(tall_top, "white"),
    ]
    lamp = quad_parallelogram(light, [278.0, 280.0, 0.0], radiance=[17, 12, 4])
    assert lamp["edge1"][2] == 0 and cross(lamp["edge1"], lamp["edge2"])[2] < 0
    fov = math.degrees(2 * math.atan(0.0125 / 0.035))  # 35 mm lens, 25 mm film
    cam = {"type": "perspective", "eye": [278, -800, 273], "look_at": [278, 0, 273],
           "up": [0, 0, 1], "fov_y": rnd(fov)}
    mats = {"white": {"albedo": [0.725, 0.71, 0.68]}, "red": {"albedo": [0.63, 0.065, 0.05]},
            "green": {"albedo": [0.14, 0.45, 0.091]}}
    return scene(
        "The Cornell box from its published geometry (mm), direct light only, seen by a perspective "
        "camera at the published position: two blocks' shadows from the ceiling light.",
        cam, mats, shapes, [lamp],
        notes="Cornell data (x, y, z), y up, maps to (X, Y, Z) = (556 - x, z, y): a proper rotation "
              "plus a shift, so handedness is kept and the red wall (x ~ 550) is at X ~ 3, on the "
              "image's left. Camera: published position 278 273 -800, direction +z, up +y, focal "
              "length 35 mm, film 25 mm: fov_y = 2 atan(12.5/35). The light is lowered from the "
              "ceiling's 548.8 to 548.7 so that it hangs just below it. Albedos approximate the "
              "published reflectance spectra in RGB; light radiance (17, 12, 4) approximates the "
              "published emission spectrum's warm tint. Non-planar published quads (floor, walls) "
              "are two-triangle meshes; blocks are 10-triangle meshes, fronts facing outwards.")


def blinds():
    # A ring light: annulus radii 0.25..0.5 at height 2.2 facing down, 64 sectors x 2 bands.
    nseg, radii, zc = 64, [0.25, 0.375, 0.5], 2.2
    pos, idx = [], []
    for r in radii:
        for k in range(nseg):
            a = 2 * math.pi * k / nseg
            pos.append([r * math.cos(a), r * math.sin(a), zc])
    for band in range(len(radii) - 1):
        for k in range(nseg):
            i0, i1 = band * nseg + k, band * nseg + (k + 1) % nseg
            o0, o1 = i0 + nseg, i1 + nseg
            # wound clockwise seen from above, so the fronts face down
            idx += [(i0, o1, o0), (i0, i1, o1)]
    ring = mesh(pos, idx, radiance=[25, 25, 25], **HIDE)
    for t in idx:
        p = ring["positions"]
        assert cross(sub(p[t[1]], p[t[0]]), sub(p[t[2]], p[t[0]]))[2] < 0
    # Venetian blind: 8 slats 2.2 long, 0.2 wide, tilted 40 degrees, 0.25 apart at height ~0.45:
    # the penumbra of each slat edge is about as wide as the spacing, so stripes overlap.
    slats, tilt, w = [], math.radians(40), 0.2
    for k in range(8):
        yc, zc2 = -0.8863 + 0.2503 * k, 0.4537
        e2 = [0, w * math.cos(tilt), w * math.sin(tilt)]
        o = [-1.1, yc - e2[1] / 2, zc2 - e2[2] / 2]
        slats.append(parallelogram(o, [2.2, 0, 0], e2, facing=[0, 0, 1], material="occluder",
                                   **HIDE))
    return scene(
        "A ring-shaped light made of 256 triangles over a venetian blind of 8 tilted slats: "
        "complex source geometry and a striped, many-edged penumbra.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4)] + slats, [ring])


def bumpy_sphere(center, radius, nlat, nlon, amp):
    """A closed UV sphere with radial bumps; poles are single vertices with triangle fans."""
    def point(th, ph):
        r = radius * (1 + amp * math.sin(7 * th) * math.cos(5 * ph))
        return [center[0] + r * math.sin(th) * math.cos(ph),
                center[1] + r * math.sin(th) * math.sin(ph),
                center[2] + r * math.cos(th)]
    pos = [point(0, 0)]
    for i in range(1, nlat):
        for j in range(nlon):
            pos.append(point(math.pi * i / nlat, 2 * math.pi * j / nlon))
    pos.append(point(math.pi, 0))
    south = len(pos) - 1

    def ring(i, j):
        return 1 + (i - 1) * nlon + j % nlon

    idx = []
    for j in range(nlon):
        idx.append((0, ring(1, j), ring(1, j + 1)))
        idx.append((south, ring(nlat - 1, j + 1), ring(nlat - 1, j)))
    for i in range(1, nlat - 1):
        for j in range(nlon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            idx += [(a, c, d), (a, d, b)]
    return pos, idx


def bench_heavy():
    pos, idx = bumpy_sphere(OCC_C, 0.28, 158, 316, 0.06)
    occ = mesh(pos, idx, nd=7, material="occluder", **HIDE)
    return scene(
        "Benchmark: the soft-shadow scene with the occluder replaced by a bumpy sphere of %d "
        "triangles (radius 0.28 at (0.2371, 0.0137, 1)): shadow-ray cost against a large mesh."
        % len(idx),
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), occ], [soft_light()])


def contact_fin():
    # The ground is modelled facing down (edge order), so the camera and the light see its back:
    # a renderer must light a receiver from whichever side the light is on.
    g = parallelogram([-2, -2, 0], [0, 4, 0], [4, 0, 0], facing=[0, 0, -1], material="ground")
    # A zero-thickness fin standing on the ground across the light's footprint (contact along
    # its foot; shadow rays from beside it run almost in its plane) and a thin plate 1.5 cm
    # above the ground (a contact shadow under a thin occluder).
    fin = parallelogram([0.1371, -1.2, 0], [0, 2.4, 0], [0, 0, 1.2], facing=[1, 0, 0],
                        material="occluder", **HIDE)
    plate = parallelogram([-1.3129, -0.4863, 0.015], [0.6, 0, 0], [0, 0.6, 0], facing=[0, 0, 1],
                          material="occluder", **HIDE)
    return scene(
        "Contact and thin occluders: a zero-thickness fin (height 1.2) standing on the ground "
        "under the middle of a 1.2 x 1.2 light at height 2, and a thin plate 1.5 cm above the "
        "ground; the ground is modelled facing down. Exposes shadow-ray offsets that leak light "
        "at contacts or self-shadow a receiver seen from its back, and occluders missed by "
        "grazing shadow rays.",
        top_down(0, 0, 4, 4), GREY, [g, fin, plate],
        [square_down([0, 0, 2], 1.2, 1.2, radiance=[20, 20, 20], **HIDE)])


def many_lights():
    # Eight lights of different size, height and power, chosen by power: two low over the
    # ground (near field: the receivers under them see them at wide angles, where MIS's cosine
    # half carries weight), one vertical panel standing near the ground's edge (receivers in
    # front see it at grazing angles, the strip behind it sees its back), the rest small and high.
    lights = [
        square_down([-1.2, 1.1, 0.35], 0.5, 0.4, radiance=[3, 3, 3], **HIDE),
        square_down([1.05, 1.2, 0.25], 0.3, 0.6, radiance=[2, 4, 2], **HIDE),
        square_down([-0.9, -1.2, 1.8], 0.6, 0.6, radiance=[15, 12, 10], **HIDE),
        square_down([0.7, -0.8, 2.4], 0.5, 0.6, radiance=[20, 20, 30], **HIDE),
        square_down([0.1, 0.2, 1.5], 0.5, 0.5, radiance=[8, 8, 8], **HIDE),
        square_down([-0.3, 1.6, 1.1], 0.6, 0.4, radiance=[4, 8, 12], **HIDE),
        square_down([1.6, -1.7, 1.0], 0.6, 0.6, radiance=[8, 5, 3], **HIDE),
        parallelogram([1.85, -1.0, 0.05], [0, 0, 0.6], [0, 2.0, 0], facing=[-1, 0, 0],
                      radiance=[6, 6, 6], **HIDE),
    ]
    occ = parallelogram([-0.2629, -0.5863, 0.7], [0.5, 0.05, 0], [-0.05, 0.45, 0],
                        facing=[0, 0, 1], material="occluder", **HIDE)
    return scene(
        "Eight lights of different size, height, colour and power chosen by power: two low "
        "near-field lights, a one-sided vertical panel near the ground's edge (seen at grazing "
        "angles from the front, its back turned to a strip of ground), five higher ones, one "
        "occluder. Exposes a light-selection pmf that does not match the choice (in the light "
        "sample and in MIS's weights) and a light emitting from its back.",
        top_down(0, 0, 4, 4), GREY, [ground(0, 0, 4, 4), occ], lights,
        render=dict(RENDER, light_selection="power"))


SCENES = {
    "soft_shadow": soft_shadow, "disk_triangle": disk_triangle,
    "triangle_square": triangle_square, "sphere_horizon": sphere_horizon,
    "two_lights": two_lights, "large_light_near": large_light_near,
    "cornell_box": cornell_box, "blinds": blinds, "bench_heavy": bench_heavy,
    "contact_fin": contact_fin, "many_lights": many_lights,
}

# ---- output: readable JSON, short containers on one line --------------------------------------


def fmt_num(x):
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def compact(v):
    if isinstance(v, dict):
        return "{" + ", ".join('"%s": %s' % (k, compact(x)) for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(compact(x) for x in v) + "]"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return fmt_num(v)


def dump(v, indent=0, width=100):
    one = compact(v)
    pad = " " * indent
    if len(one) + indent <= width or not isinstance(v, (dict, list)):
        return one
    inner = " " * (indent + 2)
    if isinstance(v, dict):
        items = ['%s"%s": %s' % (inner, k, dump(x, indent + 2, width)) for k, x in v.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if all(not isinstance(x, (dict, list)) or len(compact(x)) < 40 for x in v):
        # Pack short items (numbers, points, index triples) into lines of at most `width`.
        lines, cur = [], ""
        for x in v:
            s = compact(x)
            if cur and len(inner) + len(cur) + len(s) + 2 > width:
                lines.append(cur + ",")
                cur = ""
            cur = cur + (", " if cur else "") + s
        lines.append(cur)
        return "[\n" + "\n".join(inner + ln for ln in lines) + "\n" + pad + "]"
    return "[\n" + ",\n".join(inner + dump(x, indent + 2, width) for x in v) + "\n" + pad + "]"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    ap.add_argument("--out", default=os.path.join(ROOT, "scenes"))
    ap.add_argument("names", nargs="*", help="scenes to make (default: all)")
    args = ap.parse_args()
    names = args.names or list(SCENES)
    bad = 0
    for name in names:
        text = dump(SCENES[name]()) + "\n"
        path = os.path.join(args.out, name + ".json")
        if args.check:
            try:
                with open(path) as f:
                    same = f.read() == text
            except OSError:
                same = False
            if not same:
                print("%s: differs from tools/dev/gen_scenes.py output (regenerate it)" % path)
                bad += 1
        else:
            os.makedirs(args.out, exist_ok=True)
            tmp = path + ".tmp"
            with open(tmp, "w") as f:
                f.write(text)
            os.replace(tmp, path)
            print("%s: %d bytes" % (path, len(text)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
