# SPDX-License-Identifier: MIT OR Apache-2.0
"""Inspect: which path classes bring the light to the selected object or to a sphere around
the 3D cursor (`pathspace inspect --json`), ranked in a panel with their descriptions, and
"make edit" buttons that turn the chosen class into an LPE layer, a retarget, a colour edit or
a light link."""

import json
import math
import os
import re

import bpy

from . import cli, edits, engine, export

_TOKEN = re.compile(r"^([A-Z](?:\^[RT])?)(?:_(\{[^}]*\}|[^@\s]+))?(@\w+)?$")


def tokens(expression):
    """[(kind, object or None, region or None)] of a canonical Heckbert class expression."""
    out = []
    for t in expression.split():
        m = _TOKEN.match(t.rstrip("+*"))
        if not m:
            return []
        name = m.group(2)
        if name and name.startswith("{"):
            name = name[1:-1]
        out.append((m.group(1), name, m.group(3)[1:] if m.group(3) else None))
    return out


def object_region(ob):
    """A box region around an object's bounds (world axes of the object, its rotation as XYZ
    Euler degrees), a little larger than the bounds so that surfaces on them are inside."""
    from mathutils import Vector
    corners = [Vector(c) for c in ob.bound_box]
    lo = Vector((min(c[i] for c in corners) for i in range(3)))
    hi = Vector((max(c[i] for c in corners) for i in range(3)))
    loc, rot, scale = ob.matrix_world.decompose()
    centre = ob.matrix_world @ ((lo + hi) / 2)
    half = [abs((hi[i] - lo[i]) / 2 * scale[i]) for i in range(3)]
    size = max(max(half), 1e-3)
    half = [h + 0.01 * size + 1e-3 for h in half]
    e = rot.to_euler('XYZ')
    return {"type": "box", "center": [round(float(c), 6) for c in centre],
            "half": [round(float(h), 6) for h in half],
            "rotate": [round(math.degrees(a), 4) for a in e]}


def cursor_region(scene):
    c = scene.cursor.location
    return {"type": "sphere", "center": [round(float(x), 6) for x in c],
            "radius": float(scene.pathspace.inspect_radius)}


def region_spec(region):
    if region["type"] == "sphere":
        return "sphere:" + ",".join(repr(float(v)) for v in (*region["center"], region["radius"]))
    return "box:" + ",".join(repr(float(v)) for v in (*region["center"], *region["half"], *region["rotate"]))


class PATHSPACE_OT_inspect(bpy.types.Operator):
    """Rank the path classes that bring light to the selection (the active object's bounds or
    a sphere around the 3D cursor), with pathspace inspect"""
    bl_idname = "pathspace.inspect"
    bl_label = "Inspect"

    def execute(self, context):
        scene = context.scene
        st = scene.pathspace
        if st.inspect_selection == 'OBJECT':
            ob = context.active_object
            if ob is None or ob.type not in {'MESH', 'CURVE', 'SURFACE', 'FONT', 'META'}:
                self.report({'ERROR'}, "select an object (or inspect around the 3D cursor)")
                return {'CANCELLED'}
            region = object_region(ob)
        else:
            region = cursor_region(scene)
        w, h = export.render_size(scene)
        w = max(8, w * st.inspect_scale // 100)
        h = max(8, h * st.inspect_scale // 100)
        try:
            directory = os.path.join(cli.workdir(scene, bpy.data.filepath), "inspect")
            os.makedirs(directory, exist_ok=True)
            ex, _doc = engine.prepare(context.evaluated_depsgraph_get(), directory, width=w, height=h)
            result = cli.inspect(ex.path, region=region_spec(region), side=st.inspect_side,
                                 rank=st.inspect_rank, top=st.inspect_top,
                                 iterations=st.inspect_iterations, width=w, height=h,
                                 seed=st.seed, threads=st.threads)
        except (cli.CliError, RuntimeError, ValueError, OSError) as e:
            self.report({'ERROR'}, f"pathspace inspect: {e}")
            return {'CANCELLED'}
        fill_results(st, result, region)
        self.report({'INFO'}, st.inspect_summary)
        return {'FINISHED'}


def fill_results(st, result, region):
    st.inspect_results.clear()
    for e in result.get("entries", []):
        item = st.inspect_results.add()
        item.rank = int(e.get("rank", 0))
        item.expression = e.get("expression", "")
        item.description = e.get("description", "")
        item.share = float(e.get("share") or 0.0)
        item.flux = float(e.get("flux") or 0.0)
        item.photons = int(e.get("photons") or 0)
        item.reliable = bool(e.get("reliable", True))
    st.inspect_region = json.dumps(region)
    st.inspect_active = 0
    st.inspect_summary = (f"{result.get('classes', 0)} classes, {result.get('photons', 0)} "
                          f"{'photons' if result.get('side', 'light') == 'light' else 'importons'} "
                          f"in the selection, flux {float(result.get('flux') or 0):.3g}")


class PATHSPACE_OT_make_edit(bpy.types.Operator):
    """Make an edit (or a layer) from the chosen path class"""
    bl_idname = "pathspace.make_edit"
    bl_label = "Make Edit"
    bl_options = {'REGISTER', 'UNDO'}

    kind: bpy.props.EnumProperty(items=[
        ('LAYER', "Layer", "An LPE layer (render pass) holding this class's light"),
        ('RETARGET', "Retarget", "Move where this class's light lands (region from the selection)"),
        ('COLOR', "Colour", "Recolour this class's light"),
        ('LIGHT_LINK', "Light Link", "The class's light does not illuminate its first surface"),
    ])
    index: bpy.props.IntProperty(default=-1)

    def execute(self, context):
        st = context.scene.pathspace
        i = self.index if self.index >= 0 else st.inspect_active
        if not 0 <= i < len(st.inspect_results):
            return {'CANCELLED'}
        entry = st.inspect_results[i]
        expr = entry.expression
        if self.kind == 'LAYER':
            layer_expr = re.sub(r"@\w+", "", expr)
            bpy.ops.pathspace.layer_add(name=f"class{entry.rank}", expression=layer_expr,
                                        syntax="heckbert")
            return {'FINISHED'}
        if self.kind == 'LIGHT_LINK':
            toks = tokens(expr)
            if len(toks) < 2 or toks[0][0] != "L" or not toks[0][1] or not toks[1][1]:
                self.report({'ERROR'}, "light links need a class that starts at a named light "
                            "and meets a named object")
                return {'CANCELLED'}
            bpy.ops.pathspace.edit_add(kind='light_link', light=toks[0][1], object=toks[1][1],
                                       name=f"{toks[0][1]} does not light {toks[1][1]}")
            return {'FINISHED'}
        region = json.loads(st.inspect_region or "null")
        name = None
        if region and "@P" in expr:
            name = edits.add_region(context.scene, region, "P")
            expr = re.sub(r"@P\b", f"@{name}", expr)
        kind = 'retarget' if self.kind == 'RETARGET' else 'color'
        bpy.ops.pathspace.edit_add(kind=kind, filter=expr,
                                   region=(name or "") if kind == 'retarget' else "",
                                   side=st.inspect_side,
                                   name=f"{kind} #{entry.rank}: {entry.description[:40]}")
        return {'FINISHED'}


class PATHSPACE_UL_inspect(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row()
        row.label(text=f"{item.rank}. {100 * item.share:.1f}%", icon='NONE' if item.reliable else 'ERROR')
        row.label(text=item.expression)


class PATHSPACE_PT_inspect(bpy.types.Panel):
    bl_label = "Inspect"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "pathspace"
    COMPAT_ENGINES = {'PATHSPACE'}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context):
        st = context.scene.pathspace
        layout = self.layout
        col = layout.column()
        col.prop(st, "inspect_selection", expand=True)
        if st.inspect_selection == 'CURSOR':
            col.prop(st, "inspect_radius")
        row = col.row()
        row.prop(st, "inspect_side", expand=True)
        col.prop(st, "inspect_rank")
        row = col.row(align=True)
        row.prop(st, "inspect_top")
        row.prop(st, "inspect_iterations")
        col.prop(st, "inspect_scale")
        col.operator("pathspace.inspect", icon='VIEWZOOM')
        if not st.inspect_results:
            return
        layout.label(text=st.inspect_summary)
        layout.template_list("PATHSPACE_UL_inspect", "", st, "inspect_results", st,
                             "inspect_active", rows=4)
        if 0 <= st.inspect_active < len(st.inspect_results):
            e = st.inspect_results[st.inspect_active]
            box = layout.box()
            box.label(text=e.expression)
            for line in _wrap(e.description, 48):
                box.label(text=line)
            box.label(text=f"flux {e.flux:.3g} ({100 * e.share:.1f}%), {e.photons} photons"
                      + ("" if e.reliable else ", unreliable"))
            row = box.row(align=True)
            for kind, text in (('LAYER', "Layer"), ('RETARGET', "Retarget"), ('COLOR', "Colour"),
                               ('LIGHT_LINK', "Light Link")):
                op = row.operator("pathspace.make_edit", text=text)
                op.kind = kind
                op.index = st.inspect_active


def _wrap(text, width):
    words, lines, cur = text.split(), [], ""
    for w in words:
        if cur and len(cur) + 1 + len(w) > width:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}" if cur else w
    if cur:
        lines.append(cur)
    return lines


classes = (PATHSPACE_OT_inspect, PATHSPACE_OT_make_edit, PATHSPACE_UL_inspect, PATHSPACE_PT_inspect)
