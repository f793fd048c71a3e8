# Blender 4.5 (bpy) headless: light linking and shadow linking with two point lights.
#
# README
# ------
# Scene (Blender z-up; crates/pathspace-render/tests/render/linking.xml is the same scene in
# y-up, Blender (x, y, z) -> Mitsuba (x, z, -y)): a diffuse ball (radius 0.5, centre height 1)
# over a 10 x 10 m diffuse plane at z = 0, reflectance 0.5 both (Principled BSDF, roughness 1,
# specular IOR level 0), black world, two point lights of radius 0 and 1000 W each:
#   key  at (0, 0, 3)   (y-up (0, 3, 0))   -> Mitsuba intensity 1000 / (4 pi) = 79.577
#   fill at (3, -2, 2)  (y-up (3, 2, 2))   -> Mitsuba intensity 79.577
# Both light the ball; their shadows of the ball on the floor are disjoint (>= 6 px apart in
# the image). Camera (0, -5, 2.5) looking at (0, 0, 0.3), 40 deg horizontal FOV, 128 x 96.
# Cycles CPU, no denoising, no adaptive sampling, no clamping, light threshold 0, max bounces 8
# (diffuse 8), box pixel filter of width 1 (as the XML's box rfilter), 'Standard' view,
# linear 32-bit EXR. Three renders:
#   plain       no linking
#   lightlink   key.light_linking.receiver_collection = {ball: EXCLUDE}  (key does not light the ball)
#   shadowlink  key.light_linking.blocker_collection  = {ball: EXCLUDE}  (ball casts no key shadow)
#
# Run (Blender as a Python module, bpy 4.5 from PyPI, Python 3.11):
#   python3 -m venv /work/venv-bpy && /work/venv-bpy/bin/pip install 'bpy>=4.5,<4.6'
#   /work/venv-bpy/bin/python tools/blender/linking.py -- OUTDIR [--samples 512] [--threads 1] [--seed 0]
#   (add --analyse-only to recompute the figures from OUTDIR/blender-*.exr without rendering)
# It writes OUTDIR/blender-{plain,lightlink,shadowlink}.exr and OUTDIR/linking-figures.json and
# prints the table below.
#
# Regions (all computed geometrically from the camera model, see masks() below; a pixel is in a
# region only if all 9 points at offsets {-0.5, 0, +0.5}^2 px around its centre are):
#   ball   the camera ray hits the ball (analytic sphere)
#   keysh  the camera ray misses the ball, hits the floor (z = 0, |x|,|y| <= 5) and the segment
#          from that floor point to the key light hits the ball (key shadow of the plain render)
#   image  every pixel
# Mean luminance = 0.2126 R + 0.7152 G + 0.0722 B, averaged over the region's pixels.
#
# Measured with Blender 4.5.17 LTS (bpy), 512 samples per pixel, seed 0:
#   region  px     plain      lightlink  shadowlink   lightlink/plain  shadowlink/plain
#   ball      856  1.58191    0.63265    1.59967      0.3999           1.0112
#   keysh     786  0.42060    0.42059    1.79061      1.0000           4.2573
#   image   12288  1.00985    0.93718    1.10816      0.9280           1.0973
#   fillsh    629  0.70916    0.70834    0.71011      0.9988           1.0013   (extra: fill shadow)
# Seed 1 gives the same to within 0.05% (e.g. ball plain 1.58247, keysh shadowlink/plain 4.2583).
# Check of the W/(4 pi) conversion: the mean of plain - lightlink over 'ball' (0.949261) equals
# the analytic key direct term 0.5/pi * I cos/d^2 over the same pixels (0.949262).
import bpy, json, math, os, sys
import numpy as np

W, H = 128, 96
EYE = np.array([0.0, -5.0, 2.5])
TARGET = np.array([0.0, 0.0, 0.3])
FOV_X = math.radians(40)
BALL_C, BALL_R = np.array([0.0, 0.0, 1.0]), 0.5
KEY = np.array([0.0, 0.0, 3.0])
FILL = np.array([3.0, -2.0, 2.0])
POWER = 1000.0  # W each; Mitsuba point intensity = POWER / (4 pi)
VARIANTS = ("plain", "lightlink", "shadowlink")

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out = args[0] if args else "."
def opt(name, default):
    return int(args[args.index(name) + 1]) if name in args else default
SAMPLES, THREADS, SEED = opt("--samples", 512), opt("--threads", 1), opt("--seed", 0)


def render(variant):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = 'CYCLES'
    sc.cycles.device = 'CPU'
    sc.cycles.samples = SAMPLES
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.seed = SEED
    sc.cycles.max_bounces = 8
    sc.cycles.diffuse_bounces = 8
    sc.cycles.sample_clamp_indirect = 0.0
    sc.cycles.sample_clamp_direct = 0.0
    sc.cycles.light_sampling_threshold = 0.0
    sc.cycles.pixel_filter_type = 'BOX'
    sc.cycles.filter_width = 1.0
    sc.render.threads_mode = 'FIXED'
    sc.render.threads = THREADS
    sc.render.resolution_x, sc.render.resolution_y = W, H
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = False
    sc.view_settings.view_transform = 'Standard'
    sc.render.image_settings.file_format = 'OPEN_EXR'
    sc.render.image_settings.color_depth = '32'
    w = bpy.data.worlds.new("w"); w.use_nodes = True
    w.node_tree.nodes["Background"].inputs[1].default_value = 0.0
    sc.world = w

    def diffuse(name, c):
        m = bpy.data.materials.new(name); m.use_nodes = True
        b = m.node_tree.nodes["Principled BSDF"]
        b.inputs["Base Color"].default_value = (c, c, c, 1)
        b.inputs["Roughness"].default_value = 1.0
        b.inputs["Specular IOR Level"].default_value = 0.0
        return m
    bpy.ops.mesh.primitive_plane_add(size=10, location=(0, 0, 0))
    bpy.context.object.name = "floor"
    bpy.context.object.data.materials.append(diffuse("floor", 0.5))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=BALL_R, location=tuple(BALL_C), segments=128, ring_count=64)
    ball = bpy.context.object
    ball.name = "ball"
    bpy.ops.object.shade_smooth()
    ball.data.materials.append(diffuse("ball", 0.5))

    def point(name, pos):
        ld = bpy.data.lights.new(name, 'POINT'); ld.energy = POWER; ld.shadow_soft_size = 0.0
        ld.use_soft_falloff = False
        ob = bpy.data.objects.new(name, ld); sc.collection.objects.link(ob)
        ob.location = tuple(pos)
        return ob
    key = point("key", KEY)
    point("fill", FILL)
    if variant != "plain":
        coll = bpy.data.collections.new(f"key-{variant}")
        coll.objects.link(ball)
        if variant == "lightlink":
            key.light_linking.receiver_collection = coll
        else:
            key.light_linking.blocker_collection = coll
        coll.collection_objects[0].light_linking.link_state = 'EXCLUDE'

    cd = bpy.data.cameras.new("cam"); cd.sensor_fit = 'HORIZONTAL'; cd.angle = FOV_X
    cam = bpy.data.objects.new("cam", cd); sc.collection.objects.link(cam)
    cam.location = tuple(EYE)
    d = TARGET - EYE
    cam.rotation_euler = (math.atan2(math.hypot(d[0], d[1]), -d[2]), 0, 0)
    sc.camera = cam
    sc.render.filepath = os.path.join(out, f"blender-{variant}.exr")
    bpy.ops.render.render(write_still=True)


def load_luminance(path):
    """Rec.709 luminance of a linear EXR as an H x W array, row 0 = top of the image."""
    img = bpy.data.images.load(path)
    px = np.empty(img.size[0] * img.size[1] * 4, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(img.size[1], img.size[0], 4)[::-1]  # Blender stores rows bottom-up
    bpy.data.images.remove(img)
    return 0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]


def camera_rays(u, v):
    """Unit world directions for film points (u, v) in pixels, (0, 0) = top-left image corner,
    u right, v down. Pinhole at EYE looking at TARGET, z up, horizontal FOV FOV_X."""
    f = (TARGET - EYE) / np.linalg.norm(TARGET - EYE)
    r = np.cross(f, [0.0, 0.0, 1.0]); r /= np.linalg.norm(r)
    up = np.cross(r, f)
    t = math.tan(FOV_X / 2)
    x = (2 * u / W - 1) * t
    y = (1 - 2 * v / H) * t * H / W
    d = x[..., None] * r + y[..., None] * up + f
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def hits_ball(o, d, tmax=np.inf):
    oc = o - BALL_C
    b = (oc * d).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - BALL_R ** 2)
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return (disc > 0) & (t > 1e-6) & (t < tmax)


def masks():
    """Boolean H x W masks 'ball', 'keysh', 'fillsh' (each pixel: all 9 sub-points qualify)."""
    j, i = np.mgrid[0:H, 0:W]
    acc = {k: np.ones((H, W), bool) for k in ("ball", "keysh", "fillsh")}
    for du in (-0.5, 0.0, 0.5):
        for dv in (-0.5, 0.0, 0.5):
            d = camera_rays(i + 0.5 + du, j + 0.5 + dv)
            on_ball = hits_ball(EYE, d)
            t = np.where(d[..., 2] < 0, -EYE[2] / np.minimum(d[..., 2], -1e-12), np.inf)
            p = EYE + t[..., None] * d
            floor = (~on_ball) & np.isfinite(t) & (np.abs(p[..., 0]) <= 5) & (np.abs(p[..., 1]) <= 5)
            acc["ball"] &= on_ball
            for name, light in (("keysh", KEY), ("fillsh", FILL)):
                s = light - p
                dist = np.linalg.norm(s, axis=-1)
                acc[name] &= floor & hits_ball(p, s / dist[..., None], dist)
    return acc


def analyse():
    lum = {v: load_luminance(os.path.join(out, f"blender-{v}.exr")) for v in VARIANTS}
    m = masks()
    regions = {"ball": m["ball"], "keysh": m["keysh"], "image": np.ones((H, W), bool),
               "fillsh": m["fillsh"]}
    fig = {"blender": bpy.app.version_string, "samples": SAMPLES, "seed": SEED, "regions": {}}
    print("region  px     plain      lightlink  shadowlink   lightlink/plain  shadowlink/plain")
    for name, mask in regions.items():
        means = {v: float(lum[v][mask].mean()) for v in VARIANTS}
        r = {v: means[v] / means["plain"] for v in VARIANTS[1:]}
        fig["regions"][name] = {"pixels": int(mask.sum()), "mean": means,
                                "ratio_lightlink": r["lightlink"], "ratio_shadowlink": r["shadowlink"]}
        print(f"{name:7s} {int(mask.sum()):5d}  {means['plain']:.5f}    {means['lightlink']:.5f}    "
              f"{means['shadowlink']:.5f}      {r['lightlink']:.4f}           {r['shadowlink']:.4f}")
    with open(os.path.join(out, "linking-figures.json"), "w") as f:
        json.dump(fig, f, indent=1)


os.makedirs(out, exist_ok=True)
if "--analyse-only" not in args:
    for v in VARIANTS:
        render(v)
analyse()
