#!/usr/bin/env python3
"""Write the glTF 2.0 fixtures in scenes/gltf/ (Python standard library only; deterministic).

  cornell-box.gltf/.bin  the Cornell box of scenes/cornell-box.xml, same geometry and materials
  pieces.gltf/.bin       a "mug" of three pieces that fly apart: translation, rotation and scale
                         channels with LINEAR, CUBICSPLINE and STEP interpolation, an animated
                         point light and camera
  lights.glb             binary glTF: point, spot and directional lights, two cameras, a textured
                         quad (base colour, metallic-roughness and normal textures, embedded)

Run from the repository root: python3 tools/gltf/make_fixtures.py
"""

import json
import math
import os
import struct
import zlib

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "gltf")

FLOAT, USHORT, UINT = 5126, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


class Builder:
    """A glTF document with one binary buffer."""

    def __init__(self):
        self.bin = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": "pathspace tools/gltf/make_fixtures.py"},
            "scene": 0,
            "scenes": [{"nodes": []}],
            "nodes": [],
            "meshes": [],
            "materials": [],
            "accessors": [],
            "bufferViews": [],
            "buffers": [],
        }

    def view(self, data, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            view["target"] = target
        self.bin.extend(data)
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, target=None, bounds=False):
        """Float accessor of tuples (`kind` VEC2/VEC3/VEC4/SCALAR) or indices (`kind` index)."""
        if kind == "index":
            flat = [i for tri in values for i in tri]
            data = struct.pack("<%dI" % len(flat), *flat)
            acc = {"componentType": UINT, "count": len(flat), "type": "SCALAR"}
        else:
            rows = [v if isinstance(v, (list, tuple)) else (v,) for v in values]
            flat = [x for r in rows for x in r]
            data = struct.pack("<%df" % len(flat), *flat)
            acc = {"componentType": FLOAT, "count": len(rows), "type": kind}
            if bounds:
                n = len(rows[0])
                acc["min"] = [min(r[k] for r in rows) for k in range(n)]
                acc["max"] = [max(r[k] for r in rows) for k in range(n)]
        acc["bufferView"] = self.view(data, target)
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def mesh(self, name, mesh, material):
        positions, normals, uvs, tris = mesh
        attrs = {
            "POSITION": self.accessor(positions, "VEC3", ARRAY_BUFFER, bounds=True),
            "NORMAL": self.accessor(normals, "VEC3", ARRAY_BUFFER),
            "TEXCOORD_0": self.accessor(uvs, "VEC2", ARRAY_BUFFER),
        }
        prim = {"attributes": attrs, "indices": self.accessor(tris, "index", ELEMENT_ARRAY_BUFFER),
                "material": material}
        self.doc["meshes"].append({"name": name, "primitives": [prim]})
        return len(self.doc["meshes"]) - 1

    def material(self, m):
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def node(self, node, root=True):
        self.doc["nodes"].append(node)
        i = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(i)
        return i

    def use(self, ext):
        used = self.doc.setdefault("extensionsUsed", [])
        if ext not in used:
            used.append(ext)

    def animate(self, anim, node, path, interpolation, times, values):
        sampler = {
            "input": self.accessor(times, "SCALAR", bounds=True),
            "output": self.accessor(values, "VEC4" if path == "rotation" else "VEC3"),
            "interpolation": interpolation,
        }
        anim["samplers"].append(sampler)
        anim["channels"].append({"sampler": len(anim["samplers"]) - 1,
                                 "target": {"node": node, "path": path}})

    def finish(self):
        for key in ["meshes", "materials", "accessors", "bufferViews"]:
            if not self.doc[key]:
                del self.doc[key]
        while len(self.bin) % 4:
            self.bin.append(0)

    def write_gltf(self, name):
        self.finish()
        self.doc["buffers"] = [{"uri": name + ".bin", "byteLength": len(self.bin)}]
        with open(os.path.join(OUT, name + ".bin"), "wb") as f:
            f.write(self.bin)
        with open(os.path.join(OUT, name + ".gltf"), "w") as f:
            json.dump(self.doc, f, indent=1)
            f.write("\n")

    def write_glb(self, name):
        self.finish()
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        js = json.dumps(self.doc, separators=(",", ":")).encode()
        js += b" " * ((4 - len(js) % 4) % 4)
        body = struct.pack("<II", len(js), 0x4E4F534A) + js
        body += struct.pack("<II", len(self.bin), 0x004E4942) + bytes(self.bin)
        with open(os.path.join(OUT, name + ".glb"), "wb") as f:
            f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


def rectangle():
    """Mitsuba's rectangle: [-1,1]² at z = 0, normal +z."""
    p = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    return p, [(0, 0, 1)] * 4, [(0, 1), (1, 1), (1, 0), (0, 0)], [(0, 1, 2), (2, 3, 0)]


def cube():
    """Mitsuba's cube: [-1,1]³ with outward face normals, the quads of TriangleMesh::cube."""
    p, n, uv, t = [], [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            nv = [0.0, 0.0, 0.0]
            nv[axis] = sign
            u = [0.0, 0.0, 0.0]
            u[(axis + 1) % 3] = 1.0
            v = [nv[1] * u[2] - nv[2] * u[1], nv[2] * u[0] - nv[0] * u[2], nv[0] * u[1] - nv[1] * u[0]]
            base = len(p)
            for a, b in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
                p.append(tuple(nv[k] + u[k] * a + v[k] * b for k in range(3)))
                n.append(tuple(nv))
                uv.append(((a + 1) / 2, 1 - (b + 1) / 2))
            t += [(base, base + 1, base + 2), (base + 2, base + 3, base)]
    return p, n, uv, t


def quat(axis, degrees):
    """Quaternion (x, y, z, w) of a right-handed rotation about a unit axis."""
    h = math.radians(degrees) / 2
    return [axis[0] * math.sin(h), axis[1] * math.sin(h), axis[2] * math.sin(h), math.cos(h)]


def lambertian(b, name, rgb):
    """A non-metal without specular reflection: glTF's Lambertian BRDF."""
    b.use("KHR_materials_specular")
    return b.material({
        "name": name,
        "pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0,
                                 "roughnessFactor": 1.0},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
    })


def cornell_box():
    b = Builder()
    white = lambertian(b, "white", (0.885809, 0.698859, 0.666422))
    red = lambertian(b, "red", (0.570068, 0.0430135, 0.0443706))
    green = lambertian(b, "green", (0.105421, 0.37798, 0.076425))
    b.use("KHR_materials_emissive_strength")
    light = b.material({
        "name": "light",
        "pbrMetallicRoughness": {"baseColorFactor": [0.78, 0.78, 0.78, 1.0], "metallicFactor": 0.0,
                                 "roughnessFactor": 1.0},
        "emissiveFactor": [1.0, 12 / 17, 4 / 17],
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.0},
                       "KHR_materials_emissive_strength": {"emissiveStrength": 17.0}},
    })
    rect_white = b.mesh("rectangle_white", rectangle(), white)
    rect_red = b.mesh("rectangle_red", rectangle(), red)
    rect_green = b.mesh("rectangle_green", rectangle(), green)
    rect_light = b.mesh("rectangle_light", rectangle(), light)
    box = b.mesh("cube", cube(), white)
    X, Y = (1, 0, 0), (0, 1, 0)
    # Mitsuba applies a to_world's steps in order: scale, rotate, translate = glTF's T·R·S.
    for name, mesh, t, r, s in [
        ("floor", rect_white, (0, -1, 0), quat(X, -90), (1, 1, 1)),
        ("ceiling", rect_white, (0, 1, 0), quat(X, 90), (1, 1, 1)),
        ("back_wall", rect_white, (0, 0, -1), quat(X, 0), (1, 1, 1)),
        ("red_wall", rect_red, (-1, 0, 0), quat(Y, 90), (1, 1, 1)),
        ("green_wall", rect_green, (1, 0, 0), quat(Y, -90), (1, 1, 1)),
        ("short_box", box, (0.33, -0.7, 0.37), quat(Y, -17), (0.3, 0.3, 0.3)),
        ("tall_box", box, (-0.33, -0.4, -0.28), quat(Y, 20), (0.3, 0.6, 0.3)),
        ("light", rect_light, (0, 0.998, 0), quat(X, 90), (0.23, 0.19, 1)),
    ]:
        b.node({"name": name, "mesh": mesh, "translation": list(t), "rotation": r, "scale": list(s)})
    b.doc["cameras"] = [{"name": "camera", "type": "perspective", "perspective": {
        "yfov": math.radians(39.3), "aspectRatio": 1.0, "znear": 0.01, "zfar": 10000.0}}]
    b.node({"name": "camera", "camera": 0, "translation": [0, 0, 3.85]})
    b.write_gltf("cornell-box")


def pieces():
    b = Builder()
    b.use("KHR_lights_punctual")
    b.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"name": "bulb", "type": "point", "color": [1.0, 0.9, 0.8], "intensity": 2000.0}]}}
    floor_mat = lambertian(b, "floor", (0.6, 0.6, 0.6))
    glaze = b.material({"name": "glaze", "pbrMetallicRoughness": {
        "baseColorFactor": [0.8, 0.3, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.3}})
    floor = b.mesh("floor", rectangle(), floor_mat)
    shard = b.mesh("shard", cube(), glaze)
    b.node({"name": "floor", "mesh": floor, "rotation": quat((1, 0, 0), -90), "scale": [3, 3, 3]})
    a = b.node({"name": "mug_piece_a", "mesh": shard, "translation": [-0.25, 0.25, 0],
                "scale": [0.2, 0.25, 0.2]}, root=False)
    c = b.node({"name": "mug_piece_b", "mesh": shard, "translation": [0.25, 0.25, 0],
                "scale": [0.2, 0.25, 0.2]}, root=False)
    d = b.node({"name": "mug_piece_c", "mesh": shard, "translation": [0, 0.25, 0.3],
                "scale": [0.15, 0.2, 0.1]}, root=False)
    mug = b.node({"name": "mug", "children": [a, c, d]})
    bulb = b.node({"name": "bulb", "translation": [0, 2, 1], "extensions": {
        "KHR_lights_punctual": {"light": 0}}})
    b.doc["cameras"] = [{"name": "camera", "type": "perspective", "perspective": {
        "yfov": 0.8, "aspectRatio": 1.0, "znear": 0.01}}]
    cam = b.node({"name": "camera", "camera": 0, "translation": [0, 0.8, 3.5],
                  "rotation": quat((1, 0, 0), -10)})
    anim = {"name": "shatter", "samplers": [], "channels": []}
    times = [0.0, 0.5, 1.0]
    # LINEAR translation; CUBICSPLINE translation (in-tangent, value, out-tangent per key) and
    # LINEAR rotation; STEP scale; the whole mug turns; the light and the camera move.
    b.animate(anim, a, "translation", "LINEAR", times,
              [(-0.25, 0.25, 0), (-0.6, 0.5, 0.1), (-1.0, 0.2, 0.2)])
    b.animate(anim, c, "translation", "CUBICSPLINE", times,
              [(0, 0, 0), (0.25, 0.25, 0), (1.5, 1.0, 0),
               (0.5, 0, 0), (0.6, 0.6, 0.0), (0.5, -1.0, 0),
               (0.5, -2.0, 0), (1.0, 0.2, -0.1), (0, 0, 0)])
    b.animate(anim, c, "rotation", "LINEAR", [0.0, 1.0],
              [quat((0, 0, 1), 0), quat((0, 0, 1), -120)])
    b.animate(anim, d, "scale", "STEP", times, [(0.15, 0.2, 0.1), (0.1, 0.15, 0.08), (0.05, 0.1, 0.05)])
    b.animate(anim, mug, "rotation", "LINEAR", [0.0, 1.0], [quat((0, 1, 0), 0), quat((0, 1, 0), 60)])
    b.animate(anim, bulb, "translation", "LINEAR", [0.0, 1.0], [(0, 2, 1), (1, 2, 1)])
    b.animate(anim, cam, "translation", "LINEAR", [0.0, 1.0], [(0, 0.8, 3.5), (0.3, 0.9, 3.4)])
    b.doc["animations"] = [anim]
    b.write_gltf("pieces")


def png(width, height, pixel):
    """An 8-bit RGB PNG of pixel(x, y) -> (r, g, b)."""
    rows = b"".join(b"\x00" + bytes(c for x in range(width) for c in pixel(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b""))


def lights():
    b = Builder()
    b.use("KHR_lights_punctual")
    b.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"name": "point", "type": "point", "color": [1.0, 1.0, 1.0], "intensity": 683.0},
        {"name": "spot", "type": "spot", "intensity": 1366.0,
         "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
        {"name": "sun", "type": "directional", "color": [1.0, 0.5, 0.25], "intensity": 68.3}]}}
    images = []
    for pixel in [lambda x, y: (255, 255, 255) if (x + y) % 2 else (64, 128, 255),
                  lambda x, y: (0, 128 if x < 2 else 255, 255 if y < 2 else 0),
                  lambda x, y: (128, 128, 255)]:
        images.append({"bufferView": b.view(png(4, 4, pixel)), "mimeType": "image/png"})
    b.doc["images"] = images
    b.doc["samplers"] = [{"magFilter": 9729, "minFilter": 9729}]
    b.doc["textures"] = [{"source": i, "sampler": 0} for i in range(3)]
    tex = b.material({"name": "checker", "pbrMetallicRoughness": {
        "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1},
        "baseColorFactor": [1.0, 0.9, 0.8, 1.0]}, "normalTexture": {"index": 2, "scale": 1.0}})
    b.use("KHR_materials_transmission")
    b.use("KHR_materials_ior")
    b.use("KHR_materials_volume")
    b.use("KHR_materials_clearcoat")
    glass = b.material({"name": "glass", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.1},
                        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                                       "KHR_materials_ior": {"ior": 1.45},
                                       "KHR_materials_volume": {"thicknessFactor": 0.5,
                                                                "attenuationColor": [0.9, 0.95, 1.0],
                                                                "attenuationDistance": 2.0}}})
    coat = b.material({"name": "car_paint", "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.7, 1.0],
                                                                    "metallicFactor": 0.5, "roughnessFactor": 0.4},
                       "extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1.0,
                                                                  "clearcoatRoughnessFactor": 0.1}}})
    quad = b.mesh("quad", rectangle(), tex)
    b.node({"name": "textured_quad", "mesh": quad, "rotation": quat((1, 0, 0), -90), "scale": [2, 2, 2]})
    b.node({"name": "glass_box", "mesh": b.mesh("glass_cube", cube(), glass),
            "translation": [-0.5, 0.3, 0], "scale": [0.3, 0.3, 0.3]})
    b.node({"name": "coated_box", "mesh": b.mesh("coated_cube", cube(), coat),
            "translation": [0.5, 0.3, 0], "scale": [0.3, 0.3, 0.3]})
    for k, (name, t, r) in enumerate([("point", [0, 1.5, 0.5], quat((1, 0, 0), 0)),
                                      ("spot", [0, 2, 0], quat((1, 0, 0), -90)),
                                      ("sun", [0, 0, 0], quat((1, 0, 0), -45))]):
        b.node({"name": name + "_light", "translation": t, "rotation": r,
                "extensions": {"KHR_lights_punctual": {"light": k}}})
    b.doc["cameras"] = [
        {"name": "front", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.01}},
        {"name": "top", "type": "perspective", "perspective": {"yfov": 0.9, "aspectRatio": 1.5, "znear": 0.01}}]
    b.node({"name": "front_camera", "camera": 0, "translation": [0, 0.6, 3]})
    b.node({"name": "top_camera", "camera": 1, "translation": [0, 3, 0], "rotation": quat((1, 0, 0), -90)})
    b.write_glb("lights")


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    cornell_box()
    pieces()
    lights()
