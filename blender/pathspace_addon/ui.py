# SPDX-License-Identifier: MIT OR Apache-2.0
"""Panels: render settings, LPE layers (View Layer properties), the edit stack (Scene
properties and the 3D view's sidebar), and the operators behind their buttons."""

import os

import bpy

from . import cli, edits, engine
from .props import EDIT_KINDS, TRANSFORM_KINDS


class _EnginePanel:
    COMPAT_ENGINES = {'PATHSPACE'}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


# ------------------------------------------------------------------------------------------
# Render properties


class PATHSPACE_PT_render(_EnginePanel, bpy.types.Panel):
    bl_label = "pathspace"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "render"

    def draw(self, context):
        st = context.scene.pathspace
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        col.prop(st, "integrator")
        try:
            offered = cli.integrators()
        except cli.CliError:
            offered = None
        if offered is not None and st.integrator not in offered:
            col.label(text=f"This pathspace binary offers {', '.join(offered)}", icon='ERROR')
        col.prop(st, "samples", text="Render Samples")
        col.prop(st, "preview_samples")
        col.prop(st, "preview_scale")
        col.prop(st, "max_depth")
        col.prop(st, "seed")
        col.prop(st, "time_limit")
        if st.integrator in {'lt', 'sppm'}:
            col.prop(st, "photons")
        if st.integrator == 'sppm':
            col.prop(st, "radius")
            col.prop(st, "nee")
        col.separator()
        col.prop(st, "pixel_filter")
        col.prop(st, "threads")
        col.prop(st, "export_links")
        col.prop(st, "work_dir")
        from . import preferences
        b = preferences.binary_path()
        layout.label(text=f"Binary: {b}" if b else "pathspace binary not found (preferences)",
                     icon='CONSOLE' if b else 'ERROR')
        if engine.LAST.get("args"):
            layout.operator("pathspace.copy_command", icon='COPYDOWN')


class PATHSPACE_OT_copy_command(bpy.types.Operator):
    """Copy the command line of the last render (rerun it in a shell for the same image)"""
    bl_idname = "pathspace.copy_command"
    bl_label = "Copy Last Command Line"

    def execute(self, context):
        import shlex
        args = engine.LAST.get("args")
        if not args:
            return {'CANCELLED'}
        context.window_manager.clipboard = f"cd {shlex.quote(engine.LAST['dir'])} && " + shlex.join(args)
        return {'FINISHED'}


# ------------------------------------------------------------------------------------------
# LPE layers


class PATHSPACE_UL_layers(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "name", text="", emboss=False)
        row.label(text=item.expression)


class PATHSPACE_PT_layers(_EnginePanel, bpy.types.Panel):
    bl_label = "pathspace LPE Layers"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "view_layer"

    def draw(self, context):
        st = context.scene.pathspace
        layout = self.layout
        row = layout.row()
        row.template_list("PATHSPACE_UL_layers", "", st, "layers", st, "active_layer", rows=3)
        col = row.column(align=True)
        col.operator("pathspace.layer_add", icon='ADD', text="")
        col.operator("pathspace.layer_remove", icon='REMOVE', text="")
        if 0 <= st.active_layer < len(st.layers):
            item = st.layers[st.active_layer]
            col = layout.column()
            col.prop(item, "name")
            col.prop(item, "syntax")
            col.prop(item, "expression")
            col.label(text="Each layer is a render pass of its name (EXR layer NAME.R/G/B).")


class PATHSPACE_OT_layer_add(bpy.types.Operator):
    """Add an LPE layer (a render pass)"""
    bl_idname = "pathspace.layer_add"
    bl_label = "Add Layer"
    bl_options = {'REGISTER', 'UNDO'}

    name: bpy.props.StringProperty(default="")
    expression: bpy.props.StringProperty(default="")
    syntax: bpy.props.StringProperty(default="lpe")

    def execute(self, context):
        st = context.scene.pathspace
        item = st.layers.add()
        taken = {l.name for l in st.layers[:-1]}
        name, k = (self.name or "layer"), 1
        base = name
        while name in taken:
            k += 1
            name = f"{base}{k}"
        item.name = name
        if self.expression:
            item.expression = self.expression
            item.syntax = self.syntax
        st.active_layer = len(st.layers) - 1
        context.view_layer.update_render_passes()
        return {'FINISHED'}


class PATHSPACE_OT_layer_remove(bpy.types.Operator):
    """Remove the active LPE layer"""
    bl_idname = "pathspace.layer_remove"
    bl_label = "Remove Layer"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        st = context.scene.pathspace
        if 0 <= st.active_layer < len(st.layers):
            st.layers.remove(st.active_layer)
            st.active_layer = max(0, st.active_layer - 1)
            context.view_layer.update_render_passes()
        return {'FINISHED'}


# ------------------------------------------------------------------------------------------
# The edit stack


class PATHSPACE_UL_edits(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "name", text="", emboss=False)
        row.label(text=item.kind)


def draw_edit_stack(layout, context):
    scene = context.scene
    st = scene.pathspace
    path = edits.doc_path()
    row = layout.row(align=True)
    row.operator("pathspace.edits_load", icon='FILE_REFRESH', text="Load")
    row.operator("pathspace.edits_save", icon='FILE_TICK', text="Save")
    layout.label(text=os.path.basename(path) if path else "Save the .blend to place the edit document",
                 icon='FILE' if path and os.path.exists(path) else 'INFO')
    row = layout.row()
    row.template_list("PATHSPACE_UL_edits", "", st, "edits", st, "active_edit", rows=4)
    col = row.column(align=True)
    col.operator_menu_enum("pathspace.edit_add", "kind", icon='ADD', text="")
    col.operator("pathspace.edit_remove", icon='REMOVE', text="")
    col.separator()
    col.operator("pathspace.edit_move", icon='TRIA_UP', text="").direction = 'UP'
    col.operator("pathspace.edit_move", icon='TRIA_DOWN', text="").direction = 'DOWN'
    if not 0 <= st.active_edit < len(st.edits):
        return
    item = st.edits[st.active_edit]
    col = layout.column()
    col.use_property_split = True
    col.prop(item, "name")
    col.prop(item, "kind")
    k = item.kind
    if k in {'retarget', 'color', 'proxy'}:
        col.prop(item, "filter")
        col.prop(item, "syntax")
    if k == 'retarget':
        col.prop(item, "side")
        col.prop(item, "mode")
        if item.mode == 'region':
            col.prop(item, "region")
    if k in {'light_link', 'shadow_link'}:
        col.prop(item, "light")
    if k in {'proxy', 'light_link', 'shadow_link', 'shadow_proxy'}:
        col.prop(item, "object")
    if k in TRANSFORM_KINDS:
        col.prop(item, "translate")
        col.prop(item, "rotate")
        col.prop(item, "scale")
    if k == 'color':
        col.prop(item, "color_scale")
        col.prop(item, "color_offset")
        col.prop(item, "hue")
        col.prop(item, "saturation")
    col.prop(item, "extra")
    layout.label(text="Values with a keyframe dot animate; they are written as tracks.")
    box = layout.box()
    box.label(text="Regions (JSON)")
    box.prop(st, "regions", text="")


class PATHSPACE_PT_edits(_EnginePanel, bpy.types.Panel):
    bl_label = "pathspace Edits"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "scene"

    def draw(self, context):
        draw_edit_stack(self.layout, context)


class PATHSPACE_PT_edits_view3d(_EnginePanel, bpy.types.Panel):
    bl_label = "Edit Stack"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "pathspace"

    def draw(self, context):
        draw_edit_stack(self.layout, context)


class PATHSPACE_OT_edits_load(bpy.types.Operator):
    """Load the edit stack from the .edits.json beside the .blend"""
    bl_idname = "pathspace.edits_load"
    bl_label = "Load Edits"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: bpy.props.StringProperty(subtype='FILE_PATH', default="")

    def execute(self, context):
        path = self.filepath or edits.doc_path()
        if not path or not os.path.exists(path):
            self.report({'ERROR'}, f"no edit document at {path}")
            return {'CANCELLED'}
        try:
            edits.load_file(context.scene, path)
        except (OSError, ValueError, KeyError) as e:
            self.report({'ERROR'}, f"{path}: {e}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"loaded {len(context.scene.pathspace.edits)} edits from {path}")
        return {'FINISHED'}


class PATHSPACE_OT_edits_save(bpy.types.Operator):
    """Save the edit stack (animated values as keyframe tracks) to the .edits.json beside the
    .blend"""
    bl_idname = "pathspace.edits_save"
    bl_label = "Save Edits"

    filepath: bpy.props.StringProperty(subtype='FILE_PATH', default="")

    def execute(self, context):
        path = self.filepath or edits.doc_path()
        if not path:
            self.report({'ERROR'}, "save the .blend first (the document sits beside it)")
            return {'CANCELLED'}
        try:
            edits.write(path, edits.document(context.scene))
        except (OSError, ValueError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, f"saved {path}")
        return {'FINISHED'}


class PATHSPACE_OT_edit_add(bpy.types.Operator):
    """Add an edit to the stack"""
    bl_idname = "pathspace.edit_add"
    bl_label = "Add Edit"
    bl_options = {'REGISTER', 'UNDO'}

    kind: bpy.props.EnumProperty(items=EDIT_KINDS)
    filter: bpy.props.StringProperty(default="")
    region: bpy.props.StringProperty(default="")
    side: bpy.props.StringProperty(default="light")
    light: bpy.props.StringProperty(default="")
    object: bpy.props.StringProperty(default="")
    name: bpy.props.StringProperty(default="")

    def execute(self, context):
        st = context.scene.pathspace
        item = st.edits.add()
        item.kind = self.kind
        item.name = self.name or f"{self.kind} {len(st.edits) - 1}"
        item.filter = self.filter
        item.region = self.region
        item.side = self.side if self.side in {'light', 'eye'} else 'light'
        if self.kind == 'retarget' and not self.region:
            item.mode = 'all'
        item.light = self.light
        item.object = self.object
        st.active_edit = len(st.edits) - 1
        return {'FINISHED'}


class PATHSPACE_OT_edit_remove(bpy.types.Operator):
    """Remove the active edit"""
    bl_idname = "pathspace.edit_remove"
    bl_label = "Remove Edit"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        st = context.scene.pathspace
        if 0 <= st.active_edit < len(st.edits):
            st.edits.remove(st.active_edit)
            st.active_edit = max(0, st.active_edit - 1)
        return {'FINISHED'}


class PATHSPACE_OT_edit_move(bpy.types.Operator):
    """Move the active edit up or down the stack (retargets apply in stack order)"""
    bl_idname = "pathspace.edit_move"
    bl_label = "Move Edit"
    bl_options = {'REGISTER', 'UNDO'}

    direction: bpy.props.EnumProperty(items=[('UP', "Up", ""), ('DOWN', "Down", "")])

    def execute(self, context):
        st = context.scene.pathspace
        i = st.active_edit
        j = i - 1 if self.direction == 'UP' else i + 1
        if 0 <= i < len(st.edits) and 0 <= j < len(st.edits):
            st.edits.move(i, j)
            st.active_edit = j
        return {'FINISHED'}


# ------------------------------------------------------------------------------------------
# Export


class PATHSPACE_OT_export(bpy.types.Operator):
    """Export the scene for the pathspace command line: scene.xml, meshes/ and
    scene.edits.json (the edit stack with Blender's light and shadow linking as presets)"""
    bl_idname = "pathspace.export"
    bl_label = "Export pathspace Scene"

    directory: bpy.props.StringProperty(subtype='DIR_PATH')

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        if not self.directory:
            self.report({'ERROR'}, "no folder given")
            return {'CANCELLED'}
        os.makedirs(self.directory, exist_ok=True)
        depsgraph = context.evaluated_depsgraph_get()
        try:
            ex, doc = engine.prepare(depsgraph, self.directory)
        except (RuntimeError, ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        for w in ex.warnings:
            self.report({'WARNING'}, w)
        self.report({'INFO'}, f"exported {ex.path}" + (f" and {doc}" if doc else ""))
        return {'FINISHED'}


def menu_export(self, context):
    self.layout.operator(PATHSPACE_OT_export.bl_idname, text="pathspace (.xml + .edits.json)")


classes = (
    PATHSPACE_PT_render, PATHSPACE_OT_copy_command,
    PATHSPACE_UL_layers, PATHSPACE_PT_layers, PATHSPACE_OT_layer_add, PATHSPACE_OT_layer_remove,
    PATHSPACE_UL_edits, PATHSPACE_PT_edits, PATHSPACE_PT_edits_view3d, PATHSPACE_OT_edits_load,
    PATHSPACE_OT_edits_save, PATHSPACE_OT_edit_add, PATHSPACE_OT_edit_remove, PATHSPACE_OT_edit_move,
    PATHSPACE_OT_export,
)


def register():
    bpy.types.TOPBAR_MT_file_export.append(menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
