# SPDX-License-Identifier: MIT OR Apache-2.0
"""The "pathspace" render engine.

F12 (final render): the scene is exported to the work folder (`scene.xml`, `meshes/`,
`scene.edits.json` with the edit stack and the link presets), `pathspace render` runs with
the render properties' integrator and samples and one `--layer` per enabled LPE layer, and the
image is shown progressively from its `--preview` PNG (rewritten by pathspace about once a
second); at the end the EXR is read back: the beauty into Combined, every layer into the render
pass of its name. Escape stops pathspace, which writes the image rendered so far.

Viewport (Rendered shading): the same export seen from the viewport's view, rendered by
`pathspace render` at a reduced resolution (Viewport Resolution) with the viewport samples,
shown from its preview PNG as it refines (about once a second). Any change to the scene or the
view restarts it. It is a progressive F12-like render, not an interactive session.
"""

import os
import time

import bpy
import numpy as np

from . import cli, edits, exr, export

# The last final render (for the UI and the tests): folder, command line, output, return code.
LAST = {}


def prepare(depsgraph, directory, *, view=None, width=None, height=None, spp=None):
    """Export the scene and its edit document into `directory`: (Exported, document path or
    None when there is nothing to edit)."""
    scene = depsgraph.scene
    st = scene.pathspace
    ex = export.export(depsgraph, directory, view=view, width=width, height=height,
                       spp=spp or st.samples, max_depth=st.max_depth)
    presets = export.link_presets(scene, ex) if st.export_links else []
    doc = edits.document(scene, presets, scene_file=os.path.basename(ex.path))
    path = None
    if doc["edits"] or doc.get("regions"):
        path = os.path.join(directory, "scene.edits.json")
        edits.write(path, doc)
    else:
        stale = os.path.join(directory, "scene.edits.json")
        if os.path.exists(stale):
            os.remove(stale)
    return ex, path


def srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def load_png_linear(path):
    """A PNG (sRGB) as linear float RGBA, rows bottom-up (Blender's order), or None."""
    try:
        img = bpy.data.images.load(path, check_existing=False)
    except RuntimeError:
        return None
    try:
        w, h = img.size
        px = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    px = px.reshape(h, w, 4)
    px[..., :3] = srgb_to_linear(px[..., :3])
    return px


def rgba(rgb, flip=True):
    """H x W x 3 (row 0 at the top) -> H x W x 4 with alpha 1, rows bottom-up."""
    h, w, _ = rgb.shape
    out = np.ones((h, w, 4), np.float32)
    out[..., :3] = rgb
    return out[::-1] if flip else out


def set_pass(render_pass, pixels):
    """Fill a render pass from an H x W x C array in Blender's row order."""
    flat = np.ascontiguousarray(pixels[..., :render_pass.channels], np.float32).reshape(-1)
    render_pass.rect.foreach_set(flat)


class PathspaceRenderEngine(bpy.types.RenderEngine):
    bl_idname = "PATHSPACE"
    bl_label = "pathspace"
    bl_use_preview = False
    bl_use_postprocess = True
    bl_use_shading_nodes_custom = False

    # ------------------------------------------------------------------------------ passes

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", 'COLOR')
        for layer in scene.pathspace.layers:
            if layer.enabled:
                self.register_pass(scene, renderlayer, layer.name, 3, "RGB", 'COLOR')

    # ------------------------------------------------------------------------------ F12

    def render(self, depsgraph):
        scene = depsgraph.scene
        st = scene.pathspace
        width, height = export.render_size(scene)
        if self.is_preview:
            return
        try:
            if st.integrator not in cli.integrators():
                raise cli.CliError(f"this pathspace binary has no '{st.integrator}' integrator "
                                   f"(it offers {', '.join(cli.integrators())})")
            directory = cli.workdir(scene, bpy.data.filepath)
            ex, doc = prepare(depsgraph, directory, width=width, height=height)
            if scene.render.use_border:
                ex.warnings.append("render border is not supported: rendering the whole frame")
            for w in ex.warnings:
                self.report({'WARNING'}, w)
            layers = [l for l in st.layers if l.enabled]
            names = [l.name for l in layers]
            for n in names:
                if n in {"Combined", "R", "G", "B"} or names.count(n) > 1:
                    raise ValueError(f"LPE layer name '{n}' is taken (Combined, R, G, B and "
                                     "the other layers' names)")
            out = os.path.join(directory, "render.exr")
            preview = os.path.join(directory, "preview.png")
            for f in (out, preview):
                if os.path.exists(f):
                    os.remove(f)
            args = cli.render_args(st, ex.path, out, width=width, height=height,
                                   layers=[l.cli_arg() for l in layers], edits=doc,
                                   frame=scene.frame_current, fps=edits.fps(scene),
                                   preview=preview)
        except (cli.CliError, RuntimeError, ValueError, OSError) as e:
            self.report({'ERROR'}, f"pathspace: {e}")
            return
        for layer in layers:
            self.add_pass(layer.name, 3, "RGB")
        LAST.clear()
        LAST.update(dir=directory, args=args, output=out, exported=ex, document=doc, previews=0)
        result = self.begin_result(0, 0, width, height)
        proc = cli.Process(args, cwd=directory)
        stopped, seen = None, None
        while proc.running():
            time.sleep(0.1)
            if stopped is None and test_break(self):
                proc.stop()
                stopped = time.monotonic()
            elif stopped is not None and time.monotonic() - stopped > 30:
                proc.kill()
            try:
                m = os.stat(preview).st_mtime_ns
            except FileNotFoundError:
                m = None
            if m is not None and m != seen:
                seen = m
                px = load_png_linear(preview)
                if px is not None and px.shape[:2] == (height, width):
                    set_pass(result.layers[0].passes["Combined"], px)
                    self.update_result(result)
                    LAST["previews"] += 1
            t = proc.elapsed()
            if st.time_limit > 0:
                self.update_progress(min(t / st.time_limit, 1.0))
            self.update_stats("", f"pathspace {st.integrator}: {t:.0f} s"
                              + (" (stopping)" if stopped is not None else ""))
        rc = proc.wait()
        LAST.update(returncode=rc, stderr=proc.stderr)
        if not os.path.exists(out):
            self.report({'ERROR'}, f"pathspace: {proc.error_line()}")
            self.end_result(result, cancel=True)
            return
        try:
            planes = exr.layers(out)
        except (exr.ExrError, OSError) as e:
            self.report({'ERROR'}, f"pathspace: cannot read {out}: {e}")
            self.end_result(result, cancel=True)
            return
        rl = result.layers[0]
        set_pass(rl.passes["Combined"], rgba(planes[""]))
        for layer in layers:
            p = rl.passes.find_by_name(layer.name, "")
            if p is not None and layer.name in planes:
                set_pass(p, rgba(planes[layer.name]))
        self.end_result(result)
        LAST["stopped"] = stopped is not None
        if rc != 0 and stopped is None:
            self.report({'ERROR'}, f"pathspace: {proc.error_line()}")
        summary = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        if summary:
            self.update_stats("", summary[-1][:200])
        if not _keep_files():
            import shutil
            shutil.rmtree(os.path.join(directory, "meshes"), ignore_errors=True)
            for f in (preview, out, ex.path, doc):
                if f and os.path.exists(f):
                    os.remove(f)

    # ------------------------------------------------------------------------------ viewport

    def view_update(self, context, depsgraph):
        vp = self._viewport()
        vp.dirty = True

    def view_draw(self, context, depsgraph):
        vp = self._viewport()
        region, rv3d = context.region, context.region_data
        key = (region.width, region.height, tuple(map(tuple, rv3d.view_matrix)),
               tuple(map(tuple, rv3d.window_matrix)), context.scene.pathspace.preview_scale)
        now = time.monotonic()
        if key != vp.key:
            # The view is moving: restart once it has held still for a moment.
            vp.key, vp.moved = key, now
            vp.dirty = True
            _ensure_timer()
        if vp.dirty and now - vp.moved >= 0.15:
            vp.dirty = False
            try:
                vp.restart(context, depsgraph)
            except (cli.CliError, RuntimeError, ValueError, OSError) as e:
                vp.error = str(e)
        vp.draw(self, context)

    def _viewport(self):
        vp = getattr(self, "_vp", None)
        if vp is None:
            vp = self._vp = Viewport()
            _VIEWPORTS.add(vp)
        return vp

    def __del__(self):
        vp = getattr(self, "_vp", None)
        if vp is not None:
            vp.close()


def test_break(engine):
    """Whether the user asked the render to stop (Escape); a seam for the tests."""
    return engine.test_break()


def _keep_files():
    from . import preferences
    p = preferences.preferences()
    return True if p is None else p.keep_files


_VIEWPORTS = set()


def view_from_rv3d(rv3d, width, height, near, far):
    """The viewport's view as an export.View (perspective; orthographic views are rendered
    with a 50 degree lens)."""
    m = rv3d.view_matrix.inverted()
    wm = rv3d.window_matrix
    if rv3d.is_perspective and wm[1][1] > 0:
        import math
        fov = math.degrees(2.0 * math.atan(1.0 / wm[1][1]))
    else:
        fov = 50.0
    return export.View(m, fov, "y", near, far)


class Viewport:
    """One viewport's progressive render: a pathspace process writing a preview PNG."""

    def __init__(self):
        self.proc = None
        self.key = None
        self.moved = 0.0
        self.dirty = True
        self.error = None
        self.seen = None
        self.texture = None
        self.dir = None
        self.preview = None

    def restart(self, context, depsgraph):
        self.stop()
        scene = depsgraph.scene
        st = scene.pathspace
        region, rv3d, space = context.region, context.region_data, context.space_data
        s = int(st.preview_scale)
        w, h = max(1, region.width // s), max(1, region.height // s)
        if self.dir is None:
            base = os.path.join(bpy.app.tempdir or "/tmp", "pathspace-viewport")
            os.makedirs(base, exist_ok=True)
            import tempfile
            self.dir = tempfile.mkdtemp(dir=base)
        view = view_from_rv3d(rv3d, w, h, space.clip_start, space.clip_end)
        ex, doc = prepare(depsgraph, self.dir, view=view, width=w, height=h, spp=st.preview_samples)
        self.preview = os.path.join(self.dir, "preview.png")
        if os.path.exists(self.preview):
            os.remove(self.preview)
        args = cli.render_args(st, ex.path, os.path.join(self.dir, "final.png"), width=w,
                               height=h, edits=doc, time_s=scene.frame_current / edits.fps(scene),
                               preview=self.preview, samples=st.preview_samples)
        self.proc = cli.Process(args, cwd=self.dir)
        self.error = None
        _ensure_timer()

    def stop(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait(timeout=5)
            self.proc = None

    def close(self):
        self.stop()
        self.texture = None
        _VIEWPORTS.discard(self)

    def active(self):
        return self.dirty or (self.proc is not None and (self.proc.running() or self._changed()))

    def _changed(self):
        try:
            return os.stat(self.preview).st_mtime_ns != self.seen
        except (FileNotFoundError, TypeError):
            return False

    def draw(self, engine, context):
        import gpu
        from gpu_extras.presets import draw_texture_2d
        if self.preview and self._changed():
            self.seen = os.stat(self.preview).st_mtime_ns
            px = load_png_linear(self.preview)
            if px is not None:
                h, w = px.shape[:2]
                buf = gpu.types.Buffer('FLOAT', w * h * 4, px.reshape(-1).tolist())
                self.texture = gpu.types.GPUTexture((w, h), format='RGBA16F', data=buf)
        if self.texture is None:
            if self.error:
                import blf
                blf.position(0, 12, 12, 0)
                blf.size(0, 12)
                blf.draw(0, f"pathspace: {self.error}")
            return
        region = context.region
        gpu.state.blend_set('ALPHA_PREMULT')
        engine.bind_display_space_shader(context.scene)
        draw_texture_2d(self.texture, (0, 0), region.width, region.height)
        engine.unbind_display_space_shader()
        gpu.state.blend_set('NONE')


def _tick():
    live = [vp for vp in list(_VIEWPORTS) if vp.active()]
    if not live:
        return None
    wm = bpy.context.window_manager
    for window in getattr(wm, "windows", []):
        for area in window.screen.areas:
            if area.type == 'VIEW_3D':
                area.tag_redraw()
    return 0.2 if any(vp.dirty for vp in live) else 0.5


def _ensure_timer():
    if not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=0.5)


def compatible_panels():
    """Blender's own panels that make sense for pathspace (materials, lights, world, camera,
    object shading with light and shadow linking, output)."""
    names = [
        "RENDER_PT_format", "RENDER_PT_frame_range", "RENDER_PT_output", "RENDER_PT_color_management",
        "RENDER_PT_color_management_curves", "RENDER_PT_post_processing", "RENDER_PT_stamp",
        "RENDER_PT_encoding", "DATA_PT_context_light", "DATA_PT_light", "DATA_PT_spot",
        "DATA_PT_EEVEE_light", "DATA_PT_EEVEE_light_distance", "DATA_PT_context_camera", "DATA_PT_lens",
        "DATA_PT_camera", "DATA_PT_camera_display", "EEVEE_MATERIAL_PT_context_material",
        "EEVEE_MATERIAL_PT_surface", "EEVEE_WORLD_PT_surface", "WORLD_PT_context_world",
        "OBJECT_PT_shading", "OBJECT_PT_light_linking", "OBJECT_PT_shadow_linking",
        "VIEWLAYER_PT_layer", "MATERIAL_PT_preview",
    ]
    out = []
    for n in names:
        p = getattr(bpy.types, n, None)
        if p is not None and hasattr(p, "COMPAT_ENGINES"):
            out.append(p)
    return out


def register():
    for p in compatible_panels():
        p.COMPAT_ENGINES.add("PATHSPACE")


def unregister():
    for p in compatible_panels():
        p.COMPAT_ENGINES.discard("PATHSPACE")
    for vp in list(_VIEWPORTS):
        vp.close()


classes = (PathspaceRenderEngine,)
