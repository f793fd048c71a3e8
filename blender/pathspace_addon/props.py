# SPDX-License-Identifier: MIT OR Apache-2.0
"""Scene properties: render settings, LPE layers, the edit stack and inspect results."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

INTEGRATORS = [
    ('pt', "Path tracing", "Path tracing with next-event estimation and MIS (pathspace pt)"),
    ('lt', "Light tracing", "Paths from the lights splatted to the camera (pathspace lt)"),
    ('sppm', "SPPM", "Stochastic progressive photon mapping: renders every caustic (pathspace sppm)"),
    ('bdpt', "BDPT", "Bidirectional path tracing (only where the pathspace binary offers it)"),
]

EDIT_KINDS = [
    ('retarget', "Retarget", "Move where paths land (light side) or what a mirror shows (eye side)"),
    ('color', "Colour", "Change the colour of matching paths' light"),
    ('proxy', "Proxy", "An affine copy of an object seen only by matching paths"),
    ('light_link', "Light link", "The light does not illuminate the object"),
    ('shadow_link', "Shadow link", "The object casts no shadow from the light"),
    ('shadow_proxy', "Shadow proxy", "The object's shadow is cast by a moved copy"),
]

TRANSFORM_KINDS = {'retarget', 'proxy', 'shadow_proxy'}


def _tag_redraw(self, context):
    for window in getattr(context.window_manager, "windows", []):
        for area in window.screen.areas:
            area.tag_redraw()


class PathspaceLayer(bpy.types.PropertyGroup):
    """An LPE layer: written as an EXR layer by `pathspace render --layer` and returned as a
    render pass of the same name."""

    name: StringProperty(name="Name", default="layer",
                         description="Pass name ([A-Za-z_][A-Za-z0-9_]*, not rgba, alpha, depth or another name Nuke reserves)")
    expression: StringProperty(name="Expression", default="C <R D> .* L",
                               description="Which light transport the pass holds")
    syntax: EnumProperty(name="Syntax", items=[
        ('lpe', "OSL LPE", "OSL light path expression, read from the eye: C <R D 'floor'> .* 'key'"),
        ('heckbert', "Heckbert", "Extended Heckbert notation, read from the light: L_key S+ D_floor E"),
    ], default='lpe')
    enabled: BoolProperty(name="Enabled", default=True)

    def cli_arg(self):
        expr = self.expression.strip()
        return f"{self.name}={'lpe:' if self.syntax == 'lpe' else ''}{expr}"


class PathspaceEdit(bpy.types.PropertyGroup):
    """One edit of the stack. Transform and colour values are Blender properties, so they can
    be keyframed; on export animated values become keyframe tracks."""

    name: StringProperty(name="Name", default="edit")
    kind: EnumProperty(name="Type", items=EDIT_KINDS, default='retarget')
    enabled: BoolProperty(name="Enabled", default=True)
    filter: StringProperty(name="Filter", description="Path expression selecting the paths")
    syntax: EnumProperty(name="Syntax", items=[('heckbert', "Heckbert", ""), ('lpe', "OSL LPE", "")],
                         default='heckbert')
    side: EnumProperty(name="Side", items=[('light', "Light", "Move photons"),
                                           ('eye', "Eye", "Move eye sub-paths (reflections)")],
                       default='light')
    mode: EnumProperty(name="Mode", items=[('region', "Region", "Only vertices inside the region"),
                                           ('all', "All", "Every match")], default='region')
    region: StringProperty(name="Region", description="Source region (retarget)")
    light: StringProperty(name="Light", description="Light name (link presets)")
    object: StringProperty(name="Object", description="Object name (proxies and link presets)")
    extra: StringProperty(name="Other fields", default="{}",
                          description="The edit's other fields (JSON): anchor, bend, ...")
    translate: FloatVectorProperty(name="Translate", size=3, subtype='TRANSLATION')
    rotate: FloatVectorProperty(name="Rotate", size=3, description="Degrees about x, then y, then z")
    scale: FloatVectorProperty(name="Scale", size=3, default=(1.0, 1.0, 1.0))
    color_scale: FloatVectorProperty(name="Scale", size=3, default=(1.0, 1.0, 1.0), min=0.0,
                                     soft_max=4.0, subtype='COLOR')
    color_offset: FloatVectorProperty(name="Offset", size=3, subtype='COLOR', soft_min=-1, soft_max=1)
    hue: FloatProperty(name="Hue", description="Hue rotation in degrees", soft_min=-180, soft_max=180)
    saturation: FloatProperty(name="Saturation", default=1.0, min=0.0, soft_max=4.0)


class PathspaceInspectEntry(bpy.types.PropertyGroup):
    rank: IntProperty()
    expression: StringProperty()
    description: StringProperty()
    share: FloatProperty()
    flux: FloatProperty()
    photons: IntProperty()
    reliable: BoolProperty()


class PathspaceSettings(bpy.types.PropertyGroup):
    integrator: EnumProperty(name="Integrator", items=INTEGRATORS, default='pt', update=_tag_redraw)
    samples: IntProperty(name="Samples", default=64, min=1,
                         description="Iterations: samples per pixel (pt), light paths per pixel "
                         "(lt), photon passes (sppm)")
    preview_samples: IntProperty(name="Viewport Samples", default=256, min=1)
    max_depth: IntProperty(name="Max Depth", default=9, min=-1,
                           description="Longest path in segments (-1: unlimited; 9 = 8 bounces)")
    photons: IntProperty(name="Photons", default=0, min=0,
                         description="Light paths (lt) or photons (sppm) per iteration (0: one per pixel)")
    radius: FloatProperty(name="Radius", default=0.0, min=0.0,
                          description="SPPM initial radius in world units (0: two pixel footprints)")
    nee: BoolProperty(name="Direct light by NEE", default=False,
                      description="SPPM: next-event estimation of direct light in the eye pass")
    seed: IntProperty(name="Seed", default=0, min=0)
    threads: IntProperty(name="Threads", default=0, min=0, description="Worker threads (0: all cores)")
    time_limit: FloatProperty(name="Time Limit", default=0.0, min=0.0, unit='TIME_ABSOLUTE',
                              description="Stop after this many seconds (0: no limit)")
    pixel_filter: EnumProperty(name="Pixel Filter", items=[
        ('CYCLES', "As Cycles", "Box when Cycles' filter is Box, else gaussian"),
        ('BOX', "Box", ""), ('GAUSSIAN', "Gaussian", "Gaussian of standard deviation 0.5 px")],
        default='CYCLES')
    preview_scale: EnumProperty(name="Viewport Resolution", items=[
        ('1', "1", "Full resolution"), ('2', "1/2", ""), ('4', "1/4", ""), ('8', "1/8", "")],
        default='4')
    work_dir: StringProperty(name="Work Folder", subtype='DIR_PATH', default="",
                             description="Where renders export the scene (empty: a 'pathspace' "
                             "folder beside the .blend, or the temporary folder)")
    layers: CollectionProperty(type=PathspaceLayer)
    active_layer: IntProperty()
    edits: CollectionProperty(type=PathspaceEdit)
    active_edit: IntProperty()
    regions: StringProperty(name="Regions", default="{}",
                            description="Named regions of the edit document (JSON object)")
    export_links: BoolProperty(name="Blender Light Linking", default=True,
                               description="Render Blender's light and shadow linking as "
                               "pathspace light_link / shadow_link presets")
    # Inspect
    inspect_selection: EnumProperty(name="Selection", items=[
        ('OBJECT', "Selected Object", "The active object's bounding box"),
        ('CURSOR', "3D Cursor", "A sphere around the 3D cursor"),
    ], default='CURSOR')
    inspect_radius: FloatProperty(name="Radius", default=0.25, min=1e-4, subtype='DISTANCE')
    inspect_side: EnumProperty(name="Side", items=[
        ('light', "Light", "Where the light here comes from (photons)"),
        ('eye', "Eye", "How the region is seen (importons)")], default='light')
    inspect_rank: EnumProperty(name="Rank", items=[
        ('contribution', "Contribution", "By flux in the region"),
        ('discrimination', "Discrimination", "What is special here compared with around")],
        default='contribution')
    inspect_top: IntProperty(name="Top", default=8, min=1, max=64)
    inspect_iterations: IntProperty(name="Iterations", default=16, min=1)
    inspect_scale: IntProperty(name="Resolution %", default=50, min=1, max=100, subtype='PERCENTAGE')
    inspect_region: StringProperty(description="The last inspected region (JSON)")
    inspect_summary: StringProperty()
    inspect_results: CollectionProperty(type=PathspaceInspectEntry)
    inspect_active: IntProperty()


classes = (PathspaceLayer, PathspaceEdit, PathspaceInspectEntry, PathspaceSettings)


def register():
    bpy.types.Scene.pathspace = PointerProperty(type=PathspaceSettings)


def unregister():
    del bpy.types.Scene.pathspace
