# SPDX-License-Identifier: MIT OR Apache-2.0
"""Export a Blender scene (evaluated through a depsgraph) to pathspace's Mitsuba-XML subset.

Coordinates stay Blender's (z up, metres): Mitsuba XML has no fixed up axis, so positions in the
edit document, regions and `pathspace inspect` results are Blender world coordinates, and
rotations (degrees about x, then y, then z) are Blender's XYZ Euler angles.

What is exported, and how (see also the README's "Blender add-on" section):
* meshes (and anything `to_mesh()` converts: curves, text, metaballs), evaluated with
  modifiers, as binary PLY files in object space with corner normals (smooth/flat shading and
  custom normals as Cycles sees them) and the active UV map; the object's world matrix as
  `to_world`. An object with several materials becomes one pathspace object per material slot
  used, named `NAME.m<slot>`.
* materials: the shader node on the active Material Output's Surface socket. Principled BSDF:
  transmission >= 0.5 -> (rough)dielectric, metallic >= 0.5 -> (rough)conductor tinted by
  the base colour, specular IOR level 0 -> diffuse, otherwise (rough)plastic; roughness r ->
  alpha = r^2, smooth below r = 0.02. Diffuse, Glossy, Glass and Refraction BSDFs map the same
  way; Emission (or Principled emission) makes the object an area light. An Image Texture on
  the base colour becomes a bitmap (PNG/JPEG; other formats are saved as PNG). Other nodes
  fall back to the material's viewport colour, with a warning.
* lights, with Cycles' units: point and spot (W) -> intensity P / (4 pi) W/sr, spot size and
  blend -> cutoff_angle and beam_width; sun (W/m^2) -> directional irradiance; area (W) ->
  a one-sided rectangle or disk of radiance P / (pi A). Light radius (soft shadows) is not
  exported (pathspace's point and spot lights are points).
* the world's Background colour x strength -> a constant environment (textures: a warning).
* the scene camera (perspective; shift, depth of field and orthographic cameras are not
  supported) with the sensor fit, resolution and percentage of the render settings; the
  pixel filter as box (Box) or gaussian (others).
* Blender light linking and shadow linking collections -> `light_link` / `shadow_link`
  presets (see `link_presets`).
"""

import math
import os
import re
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import bpy
import numpy as np

SMOOTH = 0.02  # roughness below which a BSDF is exported as perfectly smooth


def fmt(v):
    """A float as the shortest text that reads back as the same 32-bit float."""
    f = float(np.float32(v))
    if f == 0.0:
        return "0"
    for digits in range(6, 10):
        s = f"{f:.{digits}g}"
        if float(np.float32(float(s))) == f:
            return s
    return repr(f)


def fmts(vs):
    return ", ".join(fmt(v) for v in vs)


_NAME_OK = re.compile(r"[^A-Za-z0-9_.\-]")


def clean_name(name):
    """A Blender name as a pathspace object name: letters, digits, '_', '.', '-' kept, anything
    else '_'; a name of digits only gets an 'o' in front (ids are numbers)."""
    n = _NAME_OK.sub("_", name) or "o"
    if n.isdigit():
        n = "o" + n
    return n


@dataclass
class Exported:
    """What an export wrote and how Blender's names map to pathspace's."""

    path: str
    width: int
    height: int
    # Blender object name -> pathspace object names (several for multi-material meshes).
    objects: dict = field(default_factory=dict)
    # Blender object name of each light (lamps and emissive meshes) -> pathspace names.
    lights: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def pathspace_names(self, blender_name):
        return self.objects.get(blender_name, [])


class _Writer:
    def __init__(self, directory, depsgraph, warnings):
        self.dir = directory
        self.depsgraph = depsgraph
        self.warnings = warnings
        self.used = set()
        self.files = set()
        self.images = {}
        meshes = os.path.join(directory, "meshes")
        os.makedirs(meshes, exist_ok=True)
        for f in os.listdir(meshes):  # meshes of an earlier export
            if f.endswith(".ply"):
                os.remove(os.path.join(meshes, f))

    def unique(self, name):
        base, n, k = clean_name(name), clean_name(name), 1
        while n in self.used:
            k += 1
            n = f"{base}.{k}"
        self.used.add(n)
        return n

    def file_base(self, key):
        """A mesh file name base of its own for a geometry (names that clean alike differ)."""
        base, n, k = clean_name(key), clean_name(key), 1
        while n in self.files:
            k += 1
            n = f"{base}.{k}"
        self.files.add(n)
        return n

    def warn(self, msg):
        if msg not in self.warnings:
            self.warnings.append(msg)


# ---------------------------------------------------------------------------------------------
# Materials


def _input(node, *names):
    for n in names:
        s = node.inputs.get(n)
        if s is not None:
            return s
    return None


def _value(node, *names, default=0.0):
    s = _input(node, *names)
    if s is None:
        return default
    v = s.default_value
    try:
        return tuple(v)
    except TypeError:
        return float(v)


def _rgb(node, *names, default=(0.8, 0.8, 0.8)):
    v = _value(node, *names, default=default)
    if isinstance(v, float):
        return (v, v, v)
    return tuple(v[:3])


def _surface_node(mat):
    if not mat or not mat.use_nodes or not mat.node_tree:
        return None
    outs = [n for n in mat.node_tree.nodes if n.type == 'OUTPUT_MATERIAL']
    out = next((n for n in outs if n.is_active_output and n.target in {'ALL', 'CYCLES'}), None)
    out = out or next((n for n in outs if n.is_active_output), None) or (outs[0] if outs else None)
    if out is None or not out.inputs["Surface"].is_linked:
        return None
    node = out.inputs["Surface"].links[0].from_node
    while node.type == 'REROUTE' and node.inputs[0].is_linked:
        node = node.inputs[0].links[0].from_node
    return node


def _texture(w, node, socket_names, default):
    """`<rgb>` for an unlinked colour socket, `<texture type="bitmap">` for an Image Texture."""
    s = _input(node, *socket_names)
    if s is not None and s.is_linked:
        src = s.links[0].from_node
        if src.type == 'TEX_IMAGE' and src.image is not None:
            path = _image_file(w, src.image)
            if path:
                return ("texture", path)
        w.warn(f"material input '{s.name}' is driven by a '{src.bl_label}' node: "
               "using its unlinked value")
    return ("rgb", _rgb(node, *socket_names, default=default))


def _image_file(w, img):
    if img.name in w.images:
        return w.images[img.name]
    path = bpy.path.abspath(img.filepath, library=img.library) if img.filepath else ""
    ok = path.lower().endswith((".png", ".jpg", ".jpeg")) and os.path.isfile(path) and not img.packed_file
    if not ok:
        path = os.path.join(w.dir, "meshes", clean_name(img.name) + ".png")
        try:
            copy = img.copy()
            copy.filepath_raw = path
            copy.file_format = 'PNG'
            copy.save()
            bpy.data.images.remove(copy)
        except (RuntimeError, ReferenceError) as e:
            w.warn(f"image '{img.name}' could not be exported ({e}): using a constant")
            path = None
    w.images[img.name] = path
    return path


def _tex_xml(name, t, ind):
    kind, v = t
    if kind == "rgb":
        return f'{ind}<rgb name="{name}" value="{fmts(v)}"/>\n'
    return (f'{ind}<texture type="bitmap" name="{name}">'
            f'<string name="filename" value={quoteattr(v)}/></texture>\n')


def material_xml(w, mat, ind="        "):
    """(bsdf xml, emitted radiance or None) for a Blender material."""
    node = _surface_node(mat)
    if node is None:
        if mat is not None and (not mat.use_nodes):
            c = tuple(mat.diffuse_color[:3])
        else:
            c = (0.8, 0.8, 0.8)
        return f'{ind}<bsdf type="diffuse"><rgb name="reflectance" value="{fmts(c)}"/></bsdf>\n', None
    t = node.type
    emission = None
    if t == 'EMISSION':
        c, s = _rgb(node, "Color", default=(1, 1, 1)), _value(node, "Strength", default=1.0)
        return (f'{ind}<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>\n',
                tuple(x * s for x in c))
    if t == 'BSDF_PRINCIPLED':
        es = _value(node, "Emission Strength", default=0.0)
        ec = _rgb(node, "Emission Color", "Emission", default=(0, 0, 0))
        if es > 0 and max(ec) > 0:
            emission = tuple(x * es for x in ec)
        rough = _value(node, "Roughness", default=0.5)
        ior = _value(node, "IOR", default=1.5)
        trans = _value(node, "Transmission Weight", "Transmission", default=0.0)
        metal = _value(node, "Metallic", default=0.0)
        spec = _value(node, "Specular IOR Level", default=0.5)
        base = _texture(w, node, ("Base Color",), (0.8, 0.8, 0.8))
        if trans >= 0.5:
            kind = "glass"
        elif metal >= 0.5:
            kind = "metal"
        elif spec <= 1e-4:
            kind = "diffuse"
        else:
            kind = "plastic"
    elif t == 'BSDF_DIFFUSE':
        kind, rough, ior = "diffuse", 1.0, 1.5
        base = _texture(w, node, ("Color",), (0.8, 0.8, 0.8))
    elif t in {'BSDF_GLOSSY', 'BSDF_ANISOTROPIC'}:
        kind, rough, ior = "metal", _value(node, "Roughness", default=0.5), 1.5
        base = _texture(w, node, ("Color",), (0.8, 0.8, 0.8))
    elif t in {'BSDF_GLASS', 'BSDF_REFRACTION'}:
        kind, rough, ior = "glass", _value(node, "Roughness", default=0.0), _value(node, "IOR", default=1.45)
        base = _texture(w, node, ("Color",), (1, 1, 1))
    else:
        w.warn(f"material '{mat.name}': shader node '{node.bl_label}' is not supported: exported "
               "as diffuse with the material's viewport colour")
        c = tuple(mat.diffuse_color[:3])
        return f'{ind}<bsdf type="diffuse"><rgb name="reflectance" value="{fmts(c)}"/></bsdf>\n', None
    alpha = max(rough, 0.0) ** 2
    smooth = rough < SMOOTH
    i2 = ind + "    "
    if kind == "diffuse":
        body = ('diffuse', _tex_xml("reflectance", base, i2))
    elif kind == "metal":
        body = ('conductor' if smooth else 'roughconductor',
                f'{i2}<string name="material" value="none"/>\n'
                + _tex_xml("specular_reflectance", base, i2)
                + ("" if smooth else f'{i2}<string name="distribution" value="ggx"/>\n'
                   f'{i2}<float name="alpha" value="{fmt(max(alpha, 1e-4))}"/>\n'))
    elif kind == "glass":
        if base[0] == "texture":
            w.warn(f"material '{mat.name}': textured glass is exported untextured")
            base = ("rgb", (1, 1, 1))
        body = ('dielectric' if smooth else 'roughdielectric',
                f'{i2}<float name="int_ior" value="{fmt(ior)}"/>\n'
                f'{i2}<float name="ext_ior" value="1"/>\n'
                + _tex_xml("specular_transmittance", base, i2)
                + ("" if smooth else f'{i2}<string name="distribution" value="ggx"/>\n'
                   f'{i2}<float name="alpha" value="{fmt(max(alpha, 1e-4))}"/>\n'))
    else:
        body = ('plastic' if smooth else 'roughplastic',
                f'{i2}<float name="int_ior" value="{fmt(ior)}"/>\n'
                f'{i2}<float name="ext_ior" value="1"/>\n'
                + _tex_xml("diffuse_reflectance", base, i2)
                + ("" if smooth else f'{i2}<string name="distribution" value="ggx"/>\n'
                   f'{i2}<float name="alpha" value="{fmt(max(alpha, 1e-4))}"/>\n'))
    return f'{ind}<bsdf type="{body[0]}">\n{body[1]}{ind}</bsdf>\n', emission


# ---------------------------------------------------------------------------------------------
# Geometry


def _matrix_xml(m, ind):
    vals = [m[r][c] for r in range(4) for c in range(4)]
    return f'{ind}<transform name="to_world"><matrix value="{" ".join(fmt(v) for v in vals)}"/></transform>\n'


def write_ply(path, positions, normals, uvs):
    """A binary little-endian PLY of unshared triangles (three vertices each)."""
    n = len(positions)
    props = ["x", "y", "z", "nx", "ny", "nz"] + (["u", "v"] if uvs is not None else [])
    cols = [positions, normals] + ([uvs] if uvs is not None else [])
    verts = np.ascontiguousarray(np.concatenate(cols, axis=1), dtype="<f4")
    faces = np.empty(n // 3, dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"] = 3
    faces["i"] = np.arange(n, dtype="<i4").reshape(-1, 3)
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {n}\n" + "".join(f"property float {p}\n" for p in props)
              + f"element face {n // 3}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(verts.tobytes())
        f.write(faces.tobytes())


def mesh_arrays(mesh):
    """Per-corner triangle arrays of a mesh: positions, normals, uvs (or None), material index
    per triangle."""
    mesh.calc_loop_triangles()
    nt = len(mesh.loop_triangles)
    tri_loops = np.empty(nt * 3, np.int32)
    mesh.loop_triangles.foreach_get("loops", tri_loops)
    tri_verts = np.empty(nt * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", tri_verts)
    mat_idx = np.empty(nt, np.int32)
    mesh.loop_triangles.foreach_get("material_index", mat_idx)
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    cn = np.empty(len(mesh.loops) * 3, np.float32)
    mesh.corner_normals.foreach_get("vector", cn)
    cn = cn.reshape(-1, 3)
    uvs = None
    if mesh.uv_layers.active is not None:
        uv = np.empty(len(mesh.loops) * 2, np.float32)
        mesh.uv_layers.active.data.foreach_get("uv", uv)
        uvs = uv.reshape(-1, 2)[tri_loops]
    return co[tri_verts], cn[tri_loops], uvs, mat_idx


# ---------------------------------------------------------------------------------------------
# Lights and camera

FOUR_PI = 4.0 * math.pi


def _axes(m):
    """Location, -Z (forward) and +Y (up) of a world matrix, normalised."""
    loc = m.to_translation()
    fwd = (m.to_3x3() @ _vec(0, 0, -1)).normalized()
    up = (m.to_3x3() @ _vec(0, 1, 0)).normalized()
    return loc, fwd, up


def _vec(*v):
    from mathutils import Vector
    return Vector(v)


def light_xml(w, name, ld, m):
    c = tuple(ld.color)
    loc, fwd, up = _axes(m)
    ind = "    "
    if ld.type == 'POINT':
        i = tuple(x * ld.energy / FOUR_PI for x in c)
        return (f'{ind}<emitter type="point" id={quoteattr(name)}>\n'
                f'{ind}    <point name="position" value="{fmts(loc)}"/>\n'
                f'{ind}    <rgb name="intensity" value="{fmts(i)}"/>\n{ind}</emitter>\n')
    if ld.type == 'SPOT':
        i = tuple(x * ld.energy / FOUR_PI for x in c)
        half = min(ld.spot_size / 2.0, math.radians(90.0))
        cos_half = math.cos(half)
        # Cycles' smooth region: spot_blend * (1 - cos(half)) of cosine inside the edge.
        cos_beam = min(1.0, cos_half + ld.spot_blend * (1.0 - cos_half))
        cutoff, beam = math.degrees(half), min(math.degrees(math.acos(cos_beam)), math.degrees(half))
        t = loc + fwd
        return (f'{ind}<emitter type="spot" id={quoteattr(name)}>\n'
                f'{ind}    <transform name="to_world"><lookat origin="{fmts(loc)}" target="{fmts(t)}" up="{fmts(up)}"/></transform>\n'
                f'{ind}    <rgb name="intensity" value="{fmts(i)}"/>\n'
                f'{ind}    <float name="cutoff_angle" value="{fmt(cutoff)}"/>\n'
                f'{ind}    <float name="beam_width" value="{fmt(beam)}"/>\n{ind}</emitter>\n')
    if ld.type == 'SUN':
        e = tuple(x * ld.energy for x in c)
        return (f'{ind}<emitter type="directional" id={quoteattr(name)}>\n'
                f'{ind}    <vector name="direction" value="{fmts(fwd)}"/>\n'
                f'{ind}    <rgb name="irradiance" value="{fmts(e)}"/>\n{ind}</emitter>\n')
    if ld.type == 'AREA':
        from mathutils import Matrix
        sx = ld.size
        sy = ld.size if ld.shape in {'SQUARE', 'DISK'} else ld.size_y
        scale = (m.to_3x3() @ _vec(1, 0, 0)).length * (m.to_3x3() @ _vec(0, 1, 0)).length
        disk = ld.shape in {'DISK', 'ELLIPSE'}
        area = (math.pi * sx * sy / 4.0 if disk else sx * sy) * scale
        rad = tuple(x * ld.energy / (math.pi * max(area, 1e-12)) for x in c)
        mm = m @ Matrix.Diagonal((sx / 2.0, sy / 2.0, 1.0, 1.0))
        shape = "disk" if disk else "rectangle"
        return (f'{ind}<shape type="{shape}" id={quoteattr(name)}>\n'
                + _matrix_xml(mm, ind + "    ")
                + f'{ind}    <boolean name="flip_normals" value="true"/>\n'
                f'{ind}    <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>\n'
                f'{ind}    <emitter type="area"><rgb name="radiance" value="{fmts(rad)}"/></emitter>\n'
                f'{ind}</shape>\n')
    w.warn(f"light '{name}' of type {ld.type} is not supported")
    return ""


def camera_fov(cam, width, height):
    """Field of view in degrees and its Mitsuba fov_axis for a Blender camera at a resolution."""
    fit = cam.sensor_fit
    if fit == 'AUTO':
        axis, sensor = ("x" if width >= height else "y"), cam.sensor_width
    elif fit == 'HORIZONTAL':
        axis, sensor = "x", cam.sensor_width
    else:
        axis, sensor = "y", cam.sensor_height
    return math.degrees(2.0 * math.atan(sensor / (2.0 * cam.lens))), axis


@dataclass
class View:
    """A camera: world matrix (Blender convention: looks down -Z, +Y up), field of view in
    degrees about an axis, clipping."""

    matrix: object
    fov: float
    fov_axis: str
    near: float = 0.01
    far: float = 10000.0


def render_size(scene):
    r = scene.render
    return (max(1, int(r.resolution_x * r.resolution_percentage / 100)),
            max(1, int(r.resolution_y * r.resolution_percentage / 100)))


def scene_view(depsgraph, width, height, warnings):
    scene = depsgraph.scene
    cam_ob = scene.camera
    if cam_ob is None:
        raise RuntimeError("the scene has no camera")
    cam_ob = cam_ob.evaluated_get(depsgraph)
    cam = cam_ob.data
    if cam.type != 'PERSP':
        warnings.append(f"camera '{cam_ob.name}': only perspective cameras are supported; "
                        "rendered as perspective")
    if abs(cam.shift_x) > 1e-6 or abs(cam.shift_y) > 1e-6:
        warnings.append(f"camera '{cam_ob.name}': lens shift is not supported")
    if cam.dof.use_dof:
        warnings.append(f"camera '{cam_ob.name}': depth of field is not supported")
    fov, axis = camera_fov(cam, width, height)
    return View(cam_ob.matrix_world.copy(), fov, axis, cam.clip_start, cam.clip_end)


def camera_xml(view, width, height, spp, max_depth, filter_type):
    loc, fwd, up = _axes(view.matrix)
    t = loc + fwd
    rf = '<rfilter type="box"/>' if filter_type == 'BOX' else '<rfilter type="gaussian"/>'
    return (f'    <integrator type="path"><integer name="max_depth" value="{int(max_depth)}"/></integrator>\n'
            '    <sensor type="perspective">\n'
            f'        <float name="fov" value="{fmt(view.fov)}"/>\n'
            f'        <string name="fov_axis" value="{view.fov_axis}"/>\n'
            f'        <float name="near_clip" value="{fmt(view.near)}"/>\n'
            f'        <float name="far_clip" value="{fmt(view.far)}"/>\n'
            f'        <transform name="to_world"><lookat origin="{fmts(loc)}" target="{fmts(t)}" up="{fmts(up)}"/></transform>\n'
            f'        <sampler type="independent"><integer name="sample_count" value="{int(spp)}"/></sampler>\n'
            '        <film type="hdrfilm">\n'
            f'            <integer name="width" value="{width}"/>\n'
            f'            <integer name="height" value="{height}"/>\n'
            f'            {rf}\n'
            '        </film>\n'
            '    </sensor>\n')


def world_xml(w, scene):
    world = scene.world
    if world is None:
        return ""
    if not world.use_nodes or not world.node_tree:
        c = tuple(world.color)
    else:
        out = next((n for n in world.node_tree.nodes
                    if n.type == 'OUTPUT_WORLD' and n.is_active_output), None)
        if out is None or not out.inputs["Surface"].is_linked:
            return ""
        node = out.inputs["Surface"].links[0].from_node
        if node.type != 'BACKGROUND':
            w.warn(f"world '{world.name}': only a Background node is supported")
            return ""
        col = node.inputs["Color"]
        if col.is_linked:
            w.warn(f"world '{world.name}': textured backgrounds are exported as their unlinked colour")
        s = node.inputs["Strength"].default_value
        c = tuple(x * s for x in col.default_value[:3])
    if max(c) <= 0.0:
        return ""
    return (f'    <emitter type="constant" id={quoteattr(w.unique("world"))}>\n'
            f'        <rgb name="radiance" value="{fmts(c)}"/>\n    </emitter>\n')


# ---------------------------------------------------------------------------------------------
# Light and shadow linking


def _link_states(coll, state=None, out=None):
    """Blender object name -> 'INCLUDE' / 'EXCLUDE' for a light or shadow linking collection
    (objects in child collections take their collection's state)."""
    out = {} if out is None else out
    # collection_objects[i] / collection_children[i] hold the link state of objects[i] /
    # children[i].
    for ob, co in zip(coll.objects, coll.collection_objects):
        out.setdefault(ob.name, state or co.light_linking.link_state)
    for child, cc in zip(coll.children, coll.collection_children):
        _link_states(child, state or cc.light_linking.link_state, out)
    return out


def _unlinked(coll, candidates):
    """The Blender objects among `candidates` a linking collection cuts off: those set to
    Exclude, and when any entry is set to Include, every object not included (Blender 4.5's
    rule)."""
    states = _link_states(coll)
    if any(s == 'INCLUDE' for s in states.values()):
        return [c for c in candidates if states.get(c) != 'INCLUDE']
    return [c for c in candidates if states.get(c) == 'EXCLUDE']


def link_presets(scene, exported):
    """`light_link` and `shadow_link` presets for the scene's Blender light and shadow linking:
    for every light (lamp or emissive mesh) with a receiver collection, one `light_link` per
    pathspace object it does not light; with a blocker collection, one `shadow_link` per object
    that casts no shadow from it."""
    presets = []
    shapes = sorted(b for b in exported.objects
                    if bpy.data.objects.get(b) is None or bpy.data.objects[b].type != 'LIGHT')
    for lname in sorted(exported.lights):
        ob = bpy.data.objects.get(lname)
        if ob is None:
            continue
        ll = ob.light_linking
        light_ids = exported.lights[lname]
        for kind, coll in (("light_link", ll.receiver_collection), ("shadow_link", ll.blocker_collection)):
            if coll is None:
                continue
            for target in _unlinked(coll, [s for s in shapes if s != lname]):
                for light_id in light_ids:
                    for obj_id in exported.objects.get(target, []):
                        presets.append({
                            "type": kind,
                            "name": f"{'light' if kind == 'light_link' else 'shadow'} link: {lname} / {target}",
                            "light": light_id,
                            "object": obj_id,
                        })
    return presets


# ---------------------------------------------------------------------------------------------
# The scene


def export(depsgraph, directory, *, view=None, width=None, height=None, spp=16, max_depth=-1,
           name="scene.xml"):
    """Write `directory/name` (and `directory/meshes/*.ply`) for the evaluated scene. `view`
    overrides the scene camera (the viewport); `width`/`height` the render size."""
    scene = depsgraph.scene
    warnings = []
    w = _Writer(directory, depsgraph, warnings)
    if width is None or height is None:
        width, height = render_size(scene)
    if view is None:
        view = scene_view(depsgraph, width, height, warnings)
    ex = Exported(os.path.join(directory, name), width, height, warnings=warnings)
    filt = getattr(getattr(scene, "cycles", None), "pixel_filter_type", 'GAUSSIAN')
    if scene.pathspace.pixel_filter != 'CYCLES':
        filt = scene.pathspace.pixel_filter
    parts = ['<?xml version="1.0" encoding="utf-8"?>\n'
             '<!-- Exported from Blender by the pathspace add-on. Blender coordinates (z up). -->\n'
             '<scene version="3.0.0">\n',
             camera_xml(view, width, height, spp, max_depth, filt)]
    # The instances' objects are valid only while the iterator is on them: geometry,
    # materials and light data are taken here, the XML is written in name order below.
    instances, geometry = [], {}
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in {'MESH', 'CURVE', 'SURFACE', 'FONT', 'META', 'LIGHT'}:
            continue
        orig = ob.original
        is_inst = inst.is_instance
        if is_inst:
            parent = inst.parent.original.name if inst.parent else ""
            key = f"{parent}.{orig.name}.{inst.random_id & 0xffffffff:08x}"
        else:
            key = orig.name
        matrix = inst.matrix_world.copy()
        if ob.type == 'LIGHT':
            instances.append((key, orig.name, is_inst, matrix, "light", _LightData(ob.data)))
            continue
        geo_key = (orig.name, ob.data.name if is_inst and ob.data is not None else None)
        if geo_key not in geometry:
            try:
                mesh = ob.to_mesh()
            except RuntimeError:
                mesh = None
            arrays = None
            if mesh is not None:
                if len(mesh.polygons):
                    arrays = mesh_arrays(mesh)
                ob.to_mesh_clear()
            geometry[geo_key] = (key, arrays)
        mats = [slot.material for slot in ob.material_slots]
        instances.append((key, orig.name, is_inst, matrix, "mesh", (geo_key, mats)))
    instances.sort(key=lambda t: t[0])
    written = {}
    for key, bname, is_inst, matrix, kind, data in instances:
        if kind == "light":
            pname = w.unique(key)
            parts.append(light_xml(w, pname, data, matrix))
            if not is_inst:
                ex.objects.setdefault(bname, []).append(pname)
                ex.lights.setdefault(bname, []).append(pname)
            continue
        geo_key, mats = data
        if geo_key not in written:
            first_key, arrays = geometry[geo_key]
            files = []
            if arrays is not None:
                pos, nrm, uvs, mat_idx = arrays
                base = w.file_base(first_key)
                for slot in sorted(set(mat_idx.tolist())):
                    sel = np.repeat(mat_idx == slot, 3)
                    fname = f"meshes/{base}.{slot}.ply"
                    write_ply(os.path.join(directory, fname), pos[sel], nrm[sel],
                              None if uvs is None else uvs[sel])
                    files.append((slot, fname))
            written[geo_key] = files
        files = written[geo_key]
        for slot, fname in files:
            mat = mats[slot] if slot < len(mats) else None
            pname = w.unique(key if len(files) == 1 else f"{key}.m{slot}")
            bsdf, emission = material_xml(w, mat)
            em = ""
            if emission is not None:
                em = f'        <emitter type="area"><rgb name="radiance" value="{fmts(emission)}"/></emitter>\n'
            parts.append(f'    <shape type="ply" id={quoteattr(pname)}>\n'
                         f'        <string name="filename" value={quoteattr(fname)}/>\n'
                         + _matrix_xml(matrix, "        ") + bsdf + em + '    </shape>\n')
            if not is_inst:
                ex.objects.setdefault(bname, []).append(pname)
                if emission is not None:
                    ex.lights.setdefault(bname, []).append(pname)
    parts.append(world_xml(w, scene))
    parts.append('</scene>\n')
    with open(ex.path, "w", encoding="utf-8") as f:
        f.write("".join(parts))
    return ex


class _LightData:
    """The light parameters the export uses, copied while the instance is valid."""

    FIELDS = ("type", "color", "energy", "spot_size", "spot_blend", "shape", "size", "size_y")

    def __init__(self, ld):
        for f in self.FIELDS:
            v = getattr(ld, f, None)
            setattr(self, f, tuple(v) if f == "color" else v)
