# SPDX-License-Identifier: MIT OR Apache-2.0
"""pathspace for Blender: a render engine driving the `pathspace` command line, with LPE
layers as render passes, Blender's light and shadow linking as pathspace presets, the edit
stack of the .edits.json beside the .blend (keyframable), and an Inspect panel that ranks the
path classes lighting a selection.

Modules: preferences (the binary), props (settings), export (bpy -> Mitsuba XML), edits (the
stack <-> edit documents), cli (running pathspace), exr (reading its EXR), engine (the
RenderEngine), ui (panels), inspect_op (Inspect and make-edit operators).
"""

import bpy
from bpy.app.handlers import persistent

# cli, export and exr are imported for scripts and tests (pathspace.export.export(...)).
from . import cli, edits, engine, export, exr, inspect_op, preferences, props, ui  # noqa: F401

_modules = (preferences, props, engine, ui, inspect_op)


@persistent
def _load_edits(_dummy=None):
    """On opening a .blend, read the .edits.json beside it into an empty edit stack."""
    import os
    path = edits.doc_path()
    for scene in bpy.data.scenes:
        st = getattr(scene, "pathspace", None)
        if st is None or len(st.edits) or not path or not os.path.exists(path):
            continue
        try:
            edits.load_file(scene, path)
        except (OSError, ValueError, KeyError) as e:
            print(f"pathspace: cannot load {path}: {e}")


def register():
    for m in _modules:
        for c in getattr(m, "classes", ()):
            bpy.utils.register_class(c)
        if hasattr(m, "register"):
            m.register()
    bpy.app.handlers.load_post.append(_load_edits)


def unregister():
    if _load_edits in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_load_edits)
    for m in reversed(_modules):
        if hasattr(m, "unregister"):
            m.unregister()
        for c in reversed(getattr(m, "classes", ())):
            bpy.utils.unregister_class(c)
