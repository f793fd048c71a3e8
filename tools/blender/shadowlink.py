# Blender 4.5 (bpy) headless: sphere over a plane, one point light, rendered with Cycles with and
# without shadow linking (the sphere excluded as a blocker of the light). Linear EXR out.
# blender/tests/test_addon.py (test_shadow_linking_matches_cycles) builds the same scene and
# compares Cycles with the pathspace add-on's render engine, where the linking becomes a
# shadow_link preset.
import bpy, math, sys
out = sys.argv[sys.argv.index("--") + 1]
def scene(link):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = 'CYCLES'
    sc.cycles.device = 'CPU'
    sc.cycles.samples = 512
    sc.cycles.use_denoising = False
    sc.cycles.max_bounces = 8
    sc.cycles.diffuse_bounces = 8
    sc.cycles.sample_clamp_indirect = 0.0
    sc.cycles.sample_clamp_direct = 0.0
    sc.render.resolution_x, sc.render.resolution_y = 128, 96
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
    # Blender is z-up: the plane at z = 0, 10 x 10 m; the sphere of radius 0.5 at height 1.
    bpy.ops.mesh.primitive_plane_add(size=10, location=(0, 0, 0))
    bpy.context.object.data.materials.append(diffuse("floor", 0.5))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0, 0, 1), segments=128, ring_count=64)
    sphere = bpy.context.object
    bpy.ops.object.shade_smooth()
    sphere.data.materials.append(diffuse("ball", 0.5))
    ld = bpy.data.lights.new("key", 'POINT'); ld.energy = 1000; ld.shadow_soft_size = 0.0
    ld.use_soft_falloff = False
    light = bpy.data.objects.new("key", ld); sc.collection.objects.link(light)
    light.location = (0, 0, 3)
    if link:
        blockers = bpy.data.collections.new("blockers")
        blockers.objects.link(sphere)
        light.light_linking.blocker_collection = blockers
        blockers.collection_objects[0].light_linking.link_state = 'EXCLUDE'
    cd = bpy.data.cameras.new("cam"); cd.sensor_fit = 'HORIZONTAL'; cd.angle = math.radians(40)
    cam = bpy.data.objects.new("cam", cd); sc.collection.objects.link(cam)
    cam.location = (0, -5, 2.5)
    d = (0 - 0, 0 - (-5), 0.3 - 2.5)
    cam.rotation_euler = (math.atan2(math.hypot(d[0], d[1]), -d[2]), 0, 0)
    sc.camera = cam
    sc.render.filepath = f"{out}/blender-{'linked' if link else 'plain'}.exr"
    bpy.ops.render.render(write_still=True)
for link in (False, True):
    scene(link)
