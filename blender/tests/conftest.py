# SPDX-License-Identifier: MIT OR Apache-2.0
"""Headless tests of the Blender add-on, with Blender as a Python module (pip `bpy` 4.5,
Python 3.11): `blender/run-tests.sh`, or `python -m pytest blender/tests` in that venv with
PATHSPACE_BIN set to a release build of the pathspace CLI.

The add-on is zipped and installed as an extension (which validates its manifest) into a
throw-away Blender user folder, enabled, and given the binary through its preference."""

import os
import shutil
import sys
import tempfile
import zipfile

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
ADDON_SRC = os.path.join(ROOT, "blender", "pathspace_addon")
MODULE = "bl_ext.user_default.pathspace"

_USER = tempfile.mkdtemp(prefix="pathspace-blender-user-")
os.environ["BLENDER_USER_RESOURCES"] = _USER

import bpy  # noqa: E402  (after BLENDER_USER_RESOURCES)
import addon_utils  # noqa: E402

sys.path.insert(0, HERE)


def pathspace_binary():
    b = os.environ.get("PATHSPACE_BIN")
    if b:
        return b
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "pathspace")


def _zip_addon(dest):
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as z:
        for root, dirs, files in os.walk(ADDON_SRC):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for n in sorted(files):
                if n.endswith(".pyc"):
                    continue
                p = os.path.join(root, n)
                z.write(p, os.path.relpath(p, ADDON_SRC))


@pytest.fixture(scope="session")
def addon(tmp_path_factory):
    binary = pathspace_binary()
    if not os.path.isfile(binary):
        pytest.exit(f"pathspace binary not found at {binary}: build it with "
                    "`cargo build --release -p pathspace-cli` or set PATHSPACE_BIN", 2)
    zpath = str(tmp_path_factory.mktemp("pkg") / "pathspace.zip")
    _zip_addon(zpath)
    bpy.utils.user_resource('EXTENSIONS', path="user_default", create=True)
    r = bpy.ops.extensions.package_install_files(filepath=zpath, repo="user_default",
                                                 enable_on_install=True)
    assert r == {'FINISHED'}
    assert MODULE in bpy.context.preferences.addons
    prefs = bpy.context.preferences.addons[MODULE].preferences
    prefs.binary = binary
    mod = sys.modules[MODULE]
    yield mod
    addon_utils.disable(MODULE)
    shutil.rmtree(_USER, ignore_errors=True)


@pytest.fixture
def workdir(tmp_path):
    return str(tmp_path)


def new_scene():
    """An empty scene (the add-on stays enabled)."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return bpy.context.scene
