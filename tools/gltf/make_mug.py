#!/usr/bin/env python3
"""Write scenes/gallery/mug.gltf/.bin: the paper's MUG (fig. 9), an animated glTF 2.0 scene.

A glass ball on a table focuses a spot light into a caustic; beside it stands a mug made of six
pieces (four wall shards, the bottom and the handle), with a stack of books behind it. From
t = 1 s to t = 1.6 s the mug shatters: its pieces fly apart and fall flat on the table. The edit
document mug.edits.json retargets the ball's caustic onto the mug; once the mug has shattered,
the retargeted light flies on through where it stood and lands on the books.

Python standard library only, deterministic. Run from the repository root:
    python3 tools/gltf/make_mug.py
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import make_fixtures as fx  # noqa: E402  (the glTF builder and shapes shared with the fixtures)

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "gallery")

MUG_AT = (0.12, 0.0, -0.06)
R_OUT, R_IN, HEIGHT, BOTTOM = 0.085, 0.075, 0.19, 0.012


def normalize(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def look_at(eye, target, up=(0, 1, 0)):
    """Quaternion (x, y, z, w) turning −Z towards target (glTF cameras and spot lights)."""
    back = normalize(tuple(e - t for e, t in zip(eye, target)))
    right = normalize(cross(up, back))
    up = cross(back, right)
    m = [[right[0], up[0], back[0]], [right[1], up[1], back[1]], [right[2], up[2], back[2]]]
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        return [(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, s / 4]
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + m[i][i] - m[j][j] - m[k][k]) * 2
    q = [0.0, 0.0, 0.0, (m[k][j] - m[j][k]) / s]
    q[i] = s / 4
    q[j] = (m[j][i] + m[i][j]) / s
    q[k] = (m[k][i] + m[i][k]) / s
    return q


class Mesh:
    """Triangles with per-vertex normals, built from quads."""

    def __init__(self):
        self.p, self.n, self.uv, self.t = [], [], [], []

    def vertex(self, p, n, uv=(0.0, 0.0)):
        self.p.append(tuple(p))
        self.n.append(normalize(n))
        self.uv.append(uv)
        return len(self.p) - 1

    def quad(self, a, b, c, d):
        """Counter-clockwise seen from the normals' side."""
        self.t += [(a, b, c), (c, d, a)]

    def flat_quad(self, corners):
        u = [corners[1][k] - corners[0][k] for k in range(3)]
        v = [corners[3][k] - corners[0][k] for k in range(3)]
        n = cross(u, v)
        self.quad(*[self.vertex(c, n) for c in corners])

    def tuple(self):
        return self.p, self.n, self.uv, self.t


def shard(a0, a1, steps=12):
    """A wall piece of the mug between angles a0 and a1 (radians), about its own centre."""
    m = Mesh()
    mid = (a0 + a1) / 2
    cx, cz = (R_OUT + R_IN) / 2 * math.cos(mid), -(R_OUT + R_IN) / 2 * math.sin(mid)
    y0, y1 = BOTTOM, HEIGHT

    def at(r, a, y):
        return (r * math.cos(a) - cx, y - (y0 + y1) / 2, -r * math.sin(a) - cz)

    angles = [a0 + (a1 - a0) * i / steps for i in range(steps + 1)]
    for r, sign in [(R_OUT, 1), (R_IN, -1)]:
        lo = [m.vertex(at(r, a, y0), (sign * math.cos(a), 0, -sign * math.sin(a))) for a in angles]
        hi = [m.vertex(at(r, a, y1), (sign * math.cos(a), 0, -sign * math.sin(a))) for a in angles]
        for i in range(steps):
            if sign > 0:
                m.quad(lo[i], lo[i + 1], hi[i + 1], hi[i])
            else:
                m.quad(lo[i + 1], lo[i], hi[i], hi[i + 1])
    for i in range(steps):
        a, b = angles[i], angles[i + 1]
        m.flat_quad([at(R_IN, a, y1), at(R_OUT, a, y1), at(R_OUT, b, y1), at(R_IN, b, y1)])
        m.flat_quad([at(R_IN, b, y0), at(R_OUT, b, y0), at(R_OUT, a, y0), at(R_IN, a, y0)])
    m.flat_quad([at(R_IN, a0, y0), at(R_OUT, a0, y0), at(R_OUT, a0, y1), at(R_IN, a0, y1)])
    m.flat_quad([at(R_OUT, a1, y0), at(R_IN, a1, y0), at(R_IN, a1, y1), at(R_OUT, a1, y1)])
    return m.tuple(), (MUG_AT[0] + cx, (y0 + y1) / 2, MUG_AT[2] + cz), mid


def bottom(steps=48):
    """The mug's bottom: a disk of thickness BOTTOM, about its own centre."""
    m = Mesh()
    h = BOTTOM / 2
    top, low = m.vertex((0, h, 0), (0, 1, 0)), m.vertex((0, -h, 0), (0, -1, 0))
    ring = [2 * math.pi * i / steps for i in range(steps + 1)]
    for i in range(steps):
        a, b = ring[i], ring[i + 1]
        pa, pb = (R_OUT * math.cos(a), -R_OUT * math.sin(a)), (R_OUT * math.cos(b), -R_OUT * math.sin(b))
        ta, tb = m.vertex((pa[0], h, pa[1]), (0, 1, 0)), m.vertex((pb[0], h, pb[1]), (0, 1, 0))
        m.t.append((top, ta, tb))
        la, lb = m.vertex((pa[0], -h, pa[1]), (0, -1, 0)), m.vertex((pb[0], -h, pb[1]), (0, -1, 0))
        m.t.append((low, lb, la))
        sa0 = m.vertex((pa[0], -h, pa[1]), (math.cos(a), 0, -math.sin(a)))
        sb0 = m.vertex((pb[0], -h, pb[1]), (math.cos(b), 0, -math.sin(b)))
        sb1 = m.vertex((pb[0], h, pb[1]), (math.cos(b), 0, -math.sin(b)))
        sa1 = m.vertex((pa[0], h, pa[1]), (math.cos(a), 0, -math.sin(a)))
        m.quad(sa0, sb0, sb1, sa1)
    return m.tuple()


def handle(major=0.05, minor=0.011, steps=24, ring=12):
    """Half a torus in the xy plane, opening towards −x, about the mug's side."""
    m = Mesh()
    rows = []
    for i in range(steps + 1):
        u = -math.pi / 2 + math.pi * i / steps
        c = (major * math.cos(u), major * math.sin(u), 0.0)
        row = []
        for j in range(ring + 1):
            v = 2 * math.pi * j / ring
            n = (math.cos(u) * math.cos(v), math.sin(u) * math.cos(v), math.sin(v))
            row.append(m.vertex(tuple(c[k] + minor * n[k] for k in range(3)), n))
        rows.append(row)
    for i in range(steps):
        for j in range(ring):
            m.quad(rows[i][j], rows[i + 1][j], rows[i + 1][j + 1], rows[i][j + 1])
    return m.tuple()


def sphere(radius, stacks=32, slices=64):
    m = Mesh()
    rows = []
    for i in range(stacks + 1):
        th = math.pi * i / stacks
        row = []
        for j in range(slices + 1):
            ph = 2 * math.pi * j / slices
            n = (math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph))
            row.append(m.vertex(tuple(radius * x for x in n), n, (j / slices, 1 - i / stacks)))
        rows.append(row)
    for i in range(stacks):
        for j in range(slices):
            a, b, c, d = rows[i][j], rows[i + 1][j], rows[i + 1][j + 1], rows[i][j + 1]
            if i > 0:
                m.t.append((a, b, d))
            if i < stacks - 1:
                m.t.append((b, c, d))
    return m.tuple()


def principled(b, name, rgb, roughness, **ext):
    mat = {"name": name, "pbrMetallicRoughness": {
        "baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0, "roughnessFactor": roughness}}
    if ext:
        mat["extensions"] = {}
        for key, value in ext.items():
            b.use(key)
            mat["extensions"][key] = value
    return b.material(mat)


def main():
    fx.OUT = OUT
    b = fx.Builder()
    b.doc["asset"]["generator"] = "pathspace tools/gltf/make_mug.py"
    X, Y = (1, 0, 0), (0, 1, 0)

    table = fx.lambertian(b, "table", (0.55, 0.42, 0.30))
    wall = fx.lambertian(b, "wall", (0.62, 0.62, 0.60))
    glaze = principled(b, "glaze", (0.80, 0.78, 0.72), 0.25)
    glass = principled(b, "glass", (1.0, 1.0, 1.0), 0.0,
                       KHR_materials_transmission={"transmissionFactor": 1.0},
                       KHR_materials_ior={"ior": 1.5},
                       KHR_materials_volume={"thicknessFactor": 0.24})
    covers = [fx.lambertian(b, f"cover_{i}", c) for i, c in
              enumerate([(0.45, 0.08, 0.07), (0.10, 0.22, 0.45), (0.60, 0.50, 0.20)])]
    b.use("KHR_materials_emissive_strength")
    lamp = b.material({
        "name": "softbox",
        "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0,
                                 "roughnessFactor": 1.0},
        "emissiveFactor": [1.0, 1.0, 1.0],
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.0},
                       "KHR_materials_emissive_strength": {"emissiveStrength": 1.6}},
    })

    b.node({"name": "table", "mesh": b.mesh("table", fx.rectangle(), table),
            "rotation": fx.quat(X, -90), "scale": [1.5, 1.2, 1]})
    b.node({"name": "wall", "mesh": b.mesh("wall", fx.rectangle(), wall),
            "translation": [0, 0.8, -0.9], "scale": [1.5, 0.8, 1]})
    b.node({"name": "softbox", "mesh": b.mesh("softbox", fx.rectangle(), lamp),
            "translation": [0.5, 1.4, 0.6], "rotation": fx.quat(X, 90), "scale": [0.35, 0.35, 1]})
    b.node({"name": "glass_ball", "mesh": b.mesh("glass_ball", sphere(0.11), glass),
            "translation": [-0.32, 0.11, 0.16]})

    cube = fx.cube()
    for i, (dx, dy, turn, size) in enumerate([
        (0.0, 0.0, 8, (0.16, 0.030, 0.11)),
        (0.01, 0.062, -5, (0.15, 0.026, 0.10)),
        (-0.01, 0.117, 14, (0.13, 0.028, 0.095)),
    ]):
        b.node({"name": f"book_{i}", "mesh": b.mesh(f"book_{i}", cube, covers[i]),
                "translation": [0.52 + dx, size[1] + dy, -0.36],
                "rotation": fx.quat(Y, turn), "scale": list(size)})

    # The mug: a parent node at its place, six pieces under it; the pieces fly apart.
    anim = {"name": "shatter", "samplers": [], "channels": []}
    mug = b.node({"name": "mug", "translation": list(MUG_AT), "children": []})
    pieces = []
    for k in range(4):
        a0 = math.radians(90 * k + 25)
        mesh, centre, mid = shard(a0, a0 + math.radians(90))
        pieces.append((f"mug_shard_{k}", b.mesh(f"mug_shard_{k}", mesh, glaze),
                       (centre[0] - MUG_AT[0], centre[1], centre[2] - MUG_AT[2]), mid))
    handle_at = (R_OUT - 0.004, 0.11, 0.0)
    pieces.append(("mug_handle", b.mesh("mug_handle", handle(), glaze), handle_at, 0.0))
    pieces.append(("mug_bottom", b.mesh("mug_bottom", bottom(), glaze), (0.0, BOTTOM / 2, 0.0), None))
    times = [0.0, 1.0, 1.3, 1.6]
    for name, mesh, at, direction in pieces:
        node = b.node({"name": name, "mesh": mesh, "translation": list(at)}, root=False)
        b.doc["nodes"][mug]["children"].append(node)
        if direction is None:
            continue
        out = (math.cos(direction), 0.0, -math.sin(direction))
        fly = 0.16 if name != "mug_handle" else 0.28
        lie = R_OUT - R_IN if name != "mug_handle" else 0.011
        path = [at, at,
                (at[0] + out[0] * fly * 0.6, at[1] + 0.05, at[2] + out[2] * fly * 0.6),
                (at[0] + out[0] * fly, lie, at[2] + out[2] * fly)]
        b.animate(anim, node, "translation", "LINEAR", times, path)
        # Tip outwards about the horizontal axis across the flight, to lie flat.
        axis = (-out[2], 0.0, out[0])
        b.animate(anim, node, "rotation", "LINEAR", times,
                  [fx.quat(axis, 0), fx.quat(axis, 0), fx.quat(axis, -40), fx.quat(axis, -90)])
    b.doc["animations"] = [anim]

    b.use("KHR_lights_punctual")
    b.doc["extensions"] = {"KHR_lights_punctual": {"lights": [{
        "name": "spot", "type": "spot", "color": [1.0, 0.95, 0.85], "intensity": 6000.0,
        "spot": {"innerConeAngle": math.radians(9), "outerConeAngle": math.radians(13)}}]}}
    eye = (-0.75, 0.75, 0.75)
    b.node({"name": "spot", "translation": list(eye), "rotation": look_at(eye, (-0.32, 0.11, 0.16)),
            "extensions": {"KHR_lights_punctual": {"light": 0}}})

    b.doc["cameras"] = [{"name": "camera", "type": "perspective", "perspective": {
        "yfov": math.radians(36), "aspectRatio": 4 / 3, "znear": 0.01, "zfar": 100.0}}]
    cam = (0.25, 0.55, 1.35)
    b.node({"name": "camera", "camera": 0, "translation": list(cam),
            "rotation": look_at(cam, (0.05, 0.08, -0.1))})
    b.write_gltf("mug")


if __name__ == "__main__":
    main()
