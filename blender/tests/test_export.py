# SPDX-License-Identifier: MIT OR Apache-2.0
"""The exporter's units against Cycles, and the panels' draw code against the add-on's
properties and operators."""

import math
import os
import types

import bpy
import numpy as np
import pytest

import scenes
from conftest import new_scene

LIGHTS = ["POINT", "SPOT", "SUN", "AREA", "WORLD", "EMISSION"]


def _light_scene(kind):
    scene = new_scene()
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    scenes.black_world(scene)
    bpy.ops.mesh.primitive_plane_add(size=10)
    bpy.context.object.data.materials.append(scenes.principled("floor", (0.5, 0.5, 0.5)))
    if kind == "WORLD":
        bg = scene.world.node_tree.nodes["Background"]
        bg.inputs[0].default_value = (0.5, 0.7, 1.0, 1)
        bg.inputs[1].default_value = 1.0
    elif kind == "EMISSION":
        bpy.ops.mesh.primitive_plane_add(size=1, location=(0, 0, 2), rotation=(math.pi, 0, 0))
        m = bpy.data.materials.new("emitter")
        m.use_nodes = True
        nt = m.node_tree
        nt.nodes.remove(nt.nodes["Principled BSDF"])
        e = nt.nodes.new("ShaderNodeEmission")
        e.inputs["Strength"].default_value = 20.0
        nt.links.new(e.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
        bpy.context.object.data.materials.append(m)
    else:
        ld = bpy.data.lights.new("lamp", kind)
        ld.energy = {"POINT": 500, "SPOT": 500, "SUN": 3, "AREA": 500}[kind]
        if kind == "AREA":
            ld.shape, ld.size, ld.size_y = 'RECTANGLE', 1.0, 0.5
        if kind == "SPOT":
            ld.spot_size, ld.spot_blend = math.radians(60), 0.3
        if kind in {"POINT", "SPOT"}:
            ld.shadow_soft_size = 0.0
        if kind == "SUN":
            ld.angle = 0.0
        ob = bpy.data.objects.new("lamp", ld)
        scene.collection.objects.link(ob)
        ob.location = (0.3, 0, 2)
        if kind != "POINT":
            ob.rotation_euler = (0.3, 0.2, 0)
    scenes.camera(scene, eye=np.array([0, -4, 4.0]), target=np.array([0, 0, 0.0]))
    return scene


@pytest.mark.parametrize("kind", LIGHTS)
def test_light_units_match_cycles(addon, workdir, kind):
    """Each kind of light over a diffuse floor: the image's mean luminance within 3% of
    Cycles' (measured: within 1%)."""
    means = {}
    for engine in ("cycles", "pathspace"):
        scene = _light_scene(kind)
        if engine == "cycles":
            scenes.cycles(scene, 32)
        else:
            scene.render.engine = 'PATHSPACE'
            st = scene.pathspace
            st.samples, st.pixel_filter = 32, 'BOX'
            st.work_dir = os.path.join(workdir, "work")
        img = scenes.render_exr(scene, os.path.join(workdir, f"{engine}.exr"))[""]
        means[engine] = float(scenes.luminance(img).mean())
    print(f"{kind}: Cycles {means['cycles']:.4f}, pathspace {means['pathspace']:.4f}")
    assert means["cycles"] > 0.01
    assert means["pathspace"] / means["cycles"] == pytest.approx(1.0, abs=0.03)


class _Layout:
    """Records a panel's draw calls and checks every property and operator it names."""

    def __init__(self):
        self.use_property_split = self.use_property_decorate = False
        self.enabled = self.active = True

    def _sub(self, *a, **k):
        return _Layout()

    row = column = box = split = column_flow = _sub

    def prop(self, data, name, **k):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no property {name}"

    def operator(self, idname, **k):
        mod, op = idname.split(".")
        assert hasattr(getattr(bpy.ops, mod), op), idname
        return _OpProps()

    def operator_menu_enum(self, idname, prop, **k):
        self.operator(idname)

    def template_list(self, listtype, _id, data, prop, active_data, active_prop, **k):
        assert hasattr(bpy.types, listtype), listtype
        assert prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties

    def label(self, **k):
        pass

    def separator(self, **k):
        pass

    def menu(self, *a, **k):
        pass


class _OpProps:
    def __setattr__(self, k, v):
        pass


def test_panels_draw(addon):
    """Every panel's draw(), with the stack, layers and inspect results filled, names only
    properties and operators that exist."""
    scene = new_scene()
    floor, ball, spot = scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    for kind, *_ in addon.props.EDIT_KINDS:
        bpy.ops.pathspace.edit_add(kind=kind)
    bpy.ops.pathspace.layer_add(name="caustic")
    e = st.inspect_results.add()
    e.expression, e.description = "L_spot S^T_ball S^T_ball X_floor@P", "caustic"
    panels = [addon.ui.PATHSPACE_PT_render, addon.ui.PATHSPACE_PT_layers,
              addon.ui.PATHSPACE_PT_edits, addon.ui.PATHSPACE_PT_edits_view3d,
              addon.inspect_op.PATHSPACE_PT_inspect]

    class Ctx:
        pass
    ctx = Ctx()
    ctx.scene, ctx.engine = scene, 'PATHSPACE'
    for integrator in ('pt', 'sppm'):
        st.integrator = integrator
        for i in range(len(st.edits)):
            st.active_edit = i
            for sel in ('OBJECT', 'CURSOR'):
                st.inspect_selection = sel
                for p in panels:
                    assert p.poll(ctx)
                    p.draw(types.SimpleNamespace(layout=_Layout()), ctx)


def test_names_materials_and_instances(addon, workdir):
    """Names pathspace cannot take are cleaned and kept apart, a mesh with two materials
    becomes one object per slot, collection instances are exported with their matrices, and
    the result loads in pathspace."""
    import subprocess
    from conftest import pathspace_binary
    scene = new_scene()
    scenes.glass_scene(scene)
    for name, x in (("a b", -1.5), ("a_b", 1.5)):
        bpy.ops.mesh.primitive_cube_add(size=0.4, location=(x, 0, 0.2))
        bpy.context.object.name = name
    bpy.ops.mesh.primitive_cube_add(size=0.4, location=(0, 1.5, 0.2))
    two = bpy.context.object
    two.name = "two"
    two.data.materials.append(scenes.principled("red", (0.8, 0.1, 0.1)))
    two.data.materials.append(scenes.principled("blue", (0.1, 0.1, 0.8)))
    for i, poly in enumerate(two.data.polygons):
        poly.material_index = i % 2
    coll = bpy.data.collections.new("props")
    bpy.ops.mesh.primitive_cone_add(radius1=0.2, depth=0.4, location=(0, 0, 0))
    cone = bpy.context.object
    cone.name = "cone"
    for c in cone.users_collection:
        c.objects.unlink(cone)
    coll.objects.link(cone)
    for k, x in enumerate((-1.0, 1.0)):
        inst = bpy.data.objects.new(f"inst{k}", None)
        inst.instance_type, inst.instance_collection = 'COLLECTION', coll
        inst.location = (x, -1.0, 0.2)
        scene.collection.objects.link(inst)
    ex = addon.export.export(bpy.context.evaluated_depsgraph_get(), workdir)
    assert ex.objects["a b"] == ["a_b"] and ex.objects["a_b"] == ["a_b.2"]
    assert ex.objects["two"] == ["two.m0", "two.m1"]
    meshes = sorted(os.listdir(os.path.join(workdir, "meshes")))
    assert len(meshes) == len(set(meshes)) == 7, meshes  # floor, ball, a b, a_b, two x 2, cone
    info = subprocess.run([pathspace_binary(), "info", ex.path], capture_output=True, text=True,
                          check=True).stdout
    names = [ln.split()[1] for ln in info.split("objects:")[1].split("lights:")[0].splitlines()[2:]]
    assert sum(n.startswith("inst") for n in names) == 2, names
    for n in ("a_b", "a_b.2", "two.m0", "two.m1", "ball", "floor", "spot"):
        assert n in names
    xml = open(ex.path).read()
    assert 'value="0.8, 0.1, 0.1"' in xml and 'value="0.1, 0.1, 0.8"' in xml
