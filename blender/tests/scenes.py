# SPDX-License-Identifier: MIT OR Apache-2.0
"""Test scenes built with bpy, and reading renders back."""

import math
import os

import bpy
import numpy as np

EYE = np.array([0.0, -5.0, 2.5])
TARGET = np.array([0.0, 0.0, 0.3])
FOV_X = math.radians(40)
BALL_C, BALL_R = np.array([0.0, 0.0, 1.0]), 0.5


def principled(name, color, roughness=1.0, specular=0.0, transmission=0.0, ior=1.5):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    b = m.node_tree.nodes["Principled BSDF"]
    b.inputs["Base Color"].default_value = (*color, 1)
    b.inputs["Roughness"].default_value = roughness
    b.inputs["Specular IOR Level"].default_value = specular
    b.inputs["Transmission Weight"].default_value = transmission
    b.inputs["IOR"].default_value = ior
    return m


def camera(scene, eye=EYE, target=TARGET, fov_x=FOV_X):
    cd = bpy.data.cameras.new("cam")
    cd.sensor_fit = 'HORIZONTAL'
    cd.angle = fov_x
    cam = bpy.data.objects.new("cam", cd)
    scene.collection.objects.link(cam)
    cam.location = tuple(eye)
    d = np.asarray(target) - np.asarray(eye)
    cam.rotation_euler = (math.atan2(math.hypot(d[0], d[1]), -d[2]), 0, math.atan2(-d[0], d[1]))
    scene.camera = cam
    return cam


def black_world(scene):
    w = bpy.data.worlds.new("w")
    w.use_nodes = True
    w.node_tree.nodes["Background"].inputs[1].default_value = 0.0
    scene.world = w


def floor_and_ball(scene, ball_material, segments=128, rings=64):
    bpy.ops.mesh.primitive_plane_add(size=10, location=(0, 0, 0))
    floor = bpy.context.object
    floor.name = "floor"
    floor.data.materials.append(principled("floor", (0.5, 0.5, 0.5)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=BALL_R, location=tuple(BALL_C),
                                         segments=segments, ring_count=rings)
    ball = bpy.context.object
    ball.name = "ball"
    bpy.ops.object.shade_smooth()
    ball.data.materials.append(ball_material)
    return floor, ball


def glass_scene(scene, size=(64, 48)):
    """A plane, a glass sphere and a spot light (the issue's test scene)."""
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    black_world(scene)
    glass = principled("glass", (1, 1, 1), roughness=0.0, specular=0.5, transmission=1.0, ior=1.5)
    floor, ball = floor_and_ball(scene, glass, segments=48, rings=24)
    ld = bpy.data.lights.new("spot", 'SPOT')
    ld.energy = 3000
    ld.spot_size = math.radians(50)
    ld.spot_blend = 0.2
    ld.shadow_soft_size = 0.0
    spot = bpy.data.objects.new("spot", ld)
    scene.collection.objects.link(spot)
    spot.location = (0.3, 0.2, 4.0)
    camera(scene)
    return floor, ball, spot


def shadow_scene(scene, link, size=(128, 96), kind="shadow"):
    """tools/blender/shadowlink.py's scene: a diffuse ball over a diffuse plane and one point
    light of 1000 W; with `link`, the ball is excluded as a blocker of the light (shadow
    linking), or with kind "light" as a receiver (light linking: the light does not light
    it)."""
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    black_world(scene)
    floor, ball = floor_and_ball(scene, principled("ball", (0.5, 0.5, 0.5)))
    ld = bpy.data.lights.new("key", 'POINT')
    ld.energy = 1000
    ld.shadow_soft_size = 0.0
    ld.use_soft_falloff = False
    light = bpy.data.objects.new("key", ld)
    scene.collection.objects.link(light)
    light.location = (0, 0, 3)
    if link:
        blockers = bpy.data.collections.new("blockers")
        blockers.objects.link(ball)
        if kind == "shadow":
            light.light_linking.blocker_collection = blockers
        else:
            light.light_linking.receiver_collection = blockers
        blockers.collection_objects[0].light_linking.link_state = 'EXCLUDE'
    camera(scene)
    return floor, ball, light


def cycles(scene, samples, seed=0):
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device = 'CPU'
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = seed
    c.max_bounces = 8
    c.diffuse_bounces = 8
    c.sample_clamp_indirect = 0.0
    c.sample_clamp_direct = 0.0
    c.light_sampling_threshold = 0.0
    c.pixel_filter_type = 'BOX'
    c.filter_width = 1.0
    scene.view_settings.view_transform = 'Standard'


def render_exr(scene, path, multilayer=False):
    """Render (F12) and write a 32-bit float EXR; returns its RGB layers {'': beauty, ...}
    (Blender's multilayer names 'ViewLayer.PASS' become 'PASS', Combined the beauty)."""
    from bl_ext.user_default.pathspace import exr
    s = scene.render.image_settings
    s.file_format = 'OPEN_EXR_MULTILAYER' if multilayer else 'OPEN_EXR'
    s.color_depth = '32'
    s.exr_codec = 'ZIP'
    scene.render.filepath = path
    scene.render.film_transparent = False
    bpy.ops.render.render(write_still=True)
    assert os.path.exists(path), f"{path} was not written"
    planes, _size = exr.read(path)
    out = {}
    for name in planes:
        if not name.endswith(".R"):
            continue
        prefix = name[:-2]
        key = prefix.split(".", 1)[1] if "." in prefix else prefix
        if key == "Combined":
            key = ""
        out[key] = np.stack([planes[prefix + "." + c] if prefix else planes[c] for c in "RGB"], -1)
    if "" not in out and "R" in planes:
        out[""] = np.stack([planes[c] for c in "RGB"], -1)
    return out


def luminance(rgb):
    return 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]


def camera_rays(u, v, w, h):
    f = (TARGET - EYE) / np.linalg.norm(TARGET - EYE)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    up = np.cross(r, f)
    t = math.tan(FOV_X / 2)
    x = (2 * u / w - 1) * t
    y = (1 - 2 * v / h) * t * h / w
    d = x[..., None] * r + y[..., None] * up + f
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def hits_ball(o, d):
    oc = o - BALL_C
    b = (oc * d).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - BALL_R ** 2)
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return (disc > 0) & (t > 1e-6)


def floor_under_ball(w, h, within=1.0):
    """Pixels (row 0 at the top) all of whose 9 sub-points see the floor within `within` m of
    the point under the ball, past the ball (the region of shadowlink.py's comparison)."""
    j, i = np.mgrid[0:h, 0:w]
    acc = np.ones((h, w), bool)
    for du in (-0.5, 0.0, 0.5):
        for dv in (-0.5, 0.0, 0.5):
            d = camera_rays(i + 0.5 + du, j + 0.5 + dv, w, h)
            t = np.where(d[..., 2] < 0, -EYE[2] / np.minimum(d[..., 2], -1e-12), np.inf)
            p = EYE + t[..., None] * d
            acc &= (~hits_ball(EYE, d)) & np.isfinite(t) & (np.hypot(p[..., 0], p[..., 1]) < within)
    return acc


def ball_pixels(w, h):
    """Pixels all of whose 9 sub-points see the ball."""
    j, i = np.mgrid[0:h, 0:w]
    acc = np.ones((h, w), bool)
    for du in (-0.5, 0.0, 0.5):
        for dv in (-0.5, 0.0, 0.5):
            acc &= hits_ball(EYE, camera_rays(i + 0.5 + du, j + 0.5 + dv, w, h))
    return acc
