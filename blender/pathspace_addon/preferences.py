# SPDX-License-Identifier: MIT OR Apache-2.0
"""Add-on preferences: where the `pathspace` binary is."""

import os
import shutil

import bpy

# The package name Blender registers the add-on under: "bl_ext.<repo>.pathspace" as an
# extension, "pathspace_addon" when installed as a legacy add-on or imported by tests.
PACKAGE = __package__


class PathspacePreferences(bpy.types.AddonPreferences):
    bl_idname = PACKAGE

    binary: bpy.props.StringProperty(
        name="pathspace binary",
        description="Path to the pathspace command line renderer (empty: 'pathspace' on PATH, "
        "or the PATHSPACE_BIN environment variable)",
        subtype='FILE_PATH',
        default="",
    )
    keep_files: bpy.props.BoolProperty(
        name="Keep exported files",
        description="Keep the exported scene, edit document and renders of the last render "
        "(in the work folder) for rerunning them with the command line",
        default=True,
    )

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "binary")
        col.prop(self, "keep_files")
        found = binary_path()
        col.label(text=f"Using: {found}" if found else "pathspace not found", icon='INFO')


def preferences():
    addon = bpy.context.preferences.addons.get(PACKAGE)
    return addon.preferences if addon else None


def binary_path():
    """The pathspace binary: the preference, else $PATHSPACE_BIN, else `pathspace` on PATH
    (None when none of these exists)."""
    prefs = preferences()
    candidates = []
    if prefs and prefs.binary:
        candidates.append(bpy.path.abspath(prefs.binary))
    if os.environ.get("PATHSPACE_BIN"):
        candidates.append(os.environ["PATHSPACE_BIN"])
    for c in candidates:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return shutil.which("pathspace")


classes = (PathspacePreferences,)
