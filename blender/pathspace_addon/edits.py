# SPDX-License-Identifier: MIT OR Apache-2.0
"""The edit stack <-> pathspace edit documents (`*.edits.json`, docs/edits.md).

The stack lives in `scene.pathspace.edits`. Transform (translate, rotate, scale) and colour
(scale, offset, hue, saturation) values are Blender properties, so they can be keyframed like
any other; `document()` writes an animated value as a keyframe track: its keys where every
F-curve of the value is linear (exact), else one key per frame of the scene's frame range
(Blender's curves sampled where pathspace renders frames, `--frame N` at time N / fps).
Loading a document turns tracks into Blender keyframes (linear, or Bezier for "smooth").
"""

import json
import os

import bpy

from .props import TRANSFORM_KINDS

COMMON = {"type", "name", "enabled", "filter", "syntax", "side", "mode", "region", "light",
          "object", "transform", "scale", "offset", "hue", "saturation"}


def doc_path(blend_path=None):
    """The edit document beside the .blend: `shot.blend` -> `shot.edits.json` (None when the
    file was never saved)."""
    blend = blend_path if blend_path is not None else bpy.data.filepath
    if not blend:
        return None
    root, _ext = os.path.splitext(blend)
    return root + ".edits.json"


def fps(scene):
    return scene.render.fps / scene.render.fps_base


def _is_track(v):
    return isinstance(v, dict) and "keys" in v


def _vec3(v):
    if isinstance(v, (int, float)):
        return [float(v)] * 3
    return [float(x) for x in v]


# ---------------------------------------------------------------------------------------------
# Loading


def _set_value(scene, item, prop, value, conv):
    """Set `item.prop` from a document value or track; tracks become keyframes."""
    if not _is_track(value):
        setattr(item, prop, conv(value))
        return
    rate = fps(scene)
    interp = 'LINEAR' if value.get("interp", "linear") == "linear" else 'BEZIER'
    path = item.path_from_id(prop)
    for key in value["keys"]:
        setattr(item, prop, conv(key["v"]))
        scene.keyframe_insert(data_path=path, frame=float(key["t"]) * rate)
    for fc in _fcurves(scene, path):
        for kp in fc.keyframe_points:
            kp.interpolation = interp
            if interp == 'BEZIER':
                kp.handle_left_type = kp.handle_right_type = 'AUTO_CLAMPED'
        fc.update()


def load_document(scene, doc):
    """Replace the stack (and the regions) with a parsed edit document."""
    st = scene.pathspace
    _clear_animation(scene)
    st.edits.clear()
    st.regions = json.dumps(doc.get("regions", {}), indent=1)
    for i, e in enumerate(doc.get("edits", [])):
        item = st.edits.add()
        item.kind = e["type"]
        item.name = e.get("name", f"edit {i}")
        item.enabled = e.get("enabled", True)
        for f in ("filter", "syntax", "side", "mode", "region", "light", "object"):
            if f in e:
                setattr(item, f, str(e[f]))
        item.extra = json.dumps({k: v for k, v in e.items() if k not in COMMON}, sort_keys=True)
        if item.kind in TRANSFORM_KINDS:
            t = e.get("transform", {})
            _set_value(scene, item, "translate", t.get("translate", [0, 0, 0]), _vec3)
            _set_value(scene, item, "rotate", t.get("rotate", [0, 0, 0]), _vec3)
            _set_value(scene, item, "scale", t.get("scale", [1, 1, 1]), _vec3)
        elif item.kind == 'color':
            _set_value(scene, item, "color_scale", e.get("scale", 1.0), _vec3)
            _set_value(scene, item, "color_offset", e.get("offset", 0.0), _vec3)
            _set_value(scene, item, "hue", e.get("hue", 0.0), float)
            _set_value(scene, item, "saturation", e.get("saturation", 1.0), float)
    st.active_edit = 0


def load_file(scene, path):
    with open(path, encoding="utf-8") as f:
        load_document(scene, json.load(f))


# ---------------------------------------------------------------------------------------------
# Writing


def _action(scene):
    ad = scene.animation_data
    return ad.action if ad else None


def _all_fcurves(scene):
    action = _action(scene)
    if action is None:
        return []
    try:
        from bpy_extras import anim_utils
        slot = scene.animation_data.action_slot
        bag = anim_utils.action_get_channelbag_for_slot(action, slot)
        if bag is not None:
            return list(bag.fcurves)
    except (ImportError, AttributeError):
        pass
    return list(getattr(action, "fcurves", []))


def _fcurves(scene, path):
    return [fc for fc in _all_fcurves(scene) if fc.data_path == path]


def _clear_animation(scene):
    action = _action(scene)
    if action is None:
        return
    for fc in _all_fcurves(scene):
        if fc.data_path.startswith("pathspace.edits["):
            try:
                scene.keyframe_delete(data_path=fc.data_path, index=fc.array_index)
            except (RuntimeError, TypeError):
                pass
    for fc in _all_fcurves(scene):
        if fc.data_path.startswith("pathspace.edits["):
            try:
                fc.id_data.fcurves.remove(fc)
            except (RuntimeError, AttributeError, ReferenceError):
                pass


def _round(v):
    # Values as 32-bit floats would read them, written short (0.1 stays 0.1).
    import numpy as np
    f = float(np.float32(v))
    for digits in range(6, 10):
        s = float(f"{f:.{digits}g}")
        if float(np.float32(s)) == f:
            return s
    return f


def value_or_track(scene, item, prop, default=None):
    """The property's value, or a keyframe track when it is animated."""
    cur = getattr(item, prop)
    vector = not isinstance(cur, (int, float))
    current = [_round(x) for x in cur] if vector else _round(cur)
    curves = _fcurves(scene, item.path_from_id(prop))
    if not curves:
        return None if current == default else current
    rate = fps(scene)
    linear = all(kp.interpolation == 'LINEAR' for fc in curves for kp in fc.keyframe_points)
    if linear:
        frames = sorted({kp.co[0] for fc in curves for kp in fc.keyframe_points})
    else:
        frames = list(range(scene.frame_start, scene.frame_end + 1))
    by_index = {fc.array_index: fc for fc in curves}
    keys = []
    for f in frames:
        if vector:
            v = [_round(by_index[i].evaluate(f)) if i in by_index else current[i]
                 for i in range(len(current))]
        else:
            v = _round(by_index[0].evaluate(f))
        keys.append({"t": _round(f / rate), "v": v})
    if len(keys) == 1:
        return keys[0]["v"]
    return {"keys": keys, "interp": "linear"}


def edit_json(scene, item):
    e = {"type": item.kind, "name": item.name}
    if not item.enabled:
        e["enabled"] = False
    k = item.kind
    if k in {'retarget', 'color', 'proxy'}:
        e["filter"] = item.filter
        if item.syntax != 'heckbert':
            e["syntax"] = item.syntax
    if k == 'retarget':
        if item.side != 'light':
            e["side"] = item.side
        if item.mode != 'region':
            e["mode"] = item.mode
        if item.mode == 'region':
            e["region"] = item.region
    if k in {'light_link', 'shadow_link'}:
        e["light"] = item.light
    if k in {'proxy', 'light_link', 'shadow_link', 'shadow_proxy'}:
        e["object"] = item.object
    try:
        extra = json.loads(item.extra or "{}")
    except json.JSONDecodeError as err:
        raise ValueError(f"edit '{item.name}': other fields are not valid JSON ({err})") from err
    e.update({kk: v for kk, v in extra.items() if kk not in COMMON})
    if k in TRANSFORM_KINDS:
        t = {}
        for prop, key, default in (("translate", "translate", [0, 0, 0]),
                                   ("rotate", "rotate", [0, 0, 0]),
                                   ("scale", "scale", [1, 1, 1])):
            v = value_or_track(scene, item, prop, default)
            if v is not None:
                t[key] = v
        e["transform"] = t
    elif k == 'color':
        for prop, key, default in (("color_scale", "scale", [1, 1, 1]),
                                   ("color_offset", "offset", [0, 0, 0]),
                                   ("hue", "hue", 0.0), ("saturation", "saturation", 1.0)):
            v = value_or_track(scene, item, prop, default)
            if v is not None:
                e[key] = v
    return e


def document(scene, presets=(), scene_file=None):
    """The stack as an edit document (a dict), with `presets` (link presets from Blender's
    light linking) after the stack."""
    st = scene.pathspace
    try:
        regions = json.loads(st.regions or "{}")
    except json.JSONDecodeError as err:
        raise ValueError(f"regions are not valid JSON ({err})") from err
    doc = {"version": 1}
    if scene_file:
        doc["scene"] = scene_file
    if regions:
        doc["regions"] = regions
    doc["edits"] = [edit_json(scene, item) for item in st.edits] + list(presets)
    return doc


def write(path, doc):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def add_region(scene, region, preferred="P"):
    """Add a region to the document, reusing a name that already holds the same region; the
    name used."""
    st = scene.pathspace
    regions = json.loads(st.regions or "{}")
    name, k = preferred, 1
    while name in regions and regions[name] != region:
        k += 1
        name = f"{preferred}{k}"
    regions[name] = region
    st.regions = json.dumps(regions, indent=1)
    return name
