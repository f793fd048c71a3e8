# SPDX-License-Identifier: MIT OR Apache-2.0
"""The add-on headless: install, render with the engine, passes, linking against Cycles, the
exported files against the CLI, the edit stack with keyframes, inspect."""

import filecmp
import json
import os
import subprocess
import time

import bpy
import numpy as np
import pytest

import scenes
from conftest import new_scene, pathspace_binary


def test_installs_as_an_extension_and_registers_the_engine(addon):
    assert "PATHSPACE" in {getattr(e, "bl_idname", None) for e in bpy.types.RenderEngine.__subclasses__()}
    scene = new_scene()
    scene.render.engine = 'PATHSPACE'
    assert scene.render.engine == 'PATHSPACE'
    assert addon.preferences.binary_path() == pathspace_binary()
    # Blender's light / shadow linking panels show for the engine.
    assert 'PATHSPACE' in bpy.types.OBJECT_PT_shading.COMPAT_ENGINES
    for op in ("inspect", "make_edit", "edits_load", "edits_save", "export", "layer_add"):
        assert hasattr(bpy.ops.pathspace, op)


def test_the_exr_reader_agrees_with_the_cli(addon, workdir):
    """The add-on's EXR reader (tiled RLE, as pathspace writes) against `pathspace compare`'s
    mean luminance, and layers that partition path space summing to the beauty."""
    scene = new_scene()
    scenes.glass_scene(scene)
    ex = addon.export.export(bpy.context.evaluated_depsgraph_get(), workdir)
    out = os.path.join(workdir, "t.exr")
    subprocess.run([pathspace_binary(), "render", ex.path, "-q", "--spp", "4", "--integrator", "sppm",
                    "--width", "80", "--height", "70", "--layer", "direct=L D E",
                    "--layer", "rest=L E | L [SG] X* E | L D X+ E", "-o", out], check=True)
    layers = addon.exr.layers(out)
    assert set(layers) == {"", "direct", "rest"}
    assert layers[""].shape == (70, 80, 3)
    cmp = subprocess.run([pathspace_binary(), "compare", out, out], capture_output=True,
                         text=True, check=True).stdout
    cli_mean = float(cmp.split("mean luminance")[1].split()[0])
    assert scenes.luminance(layers[""]).mean() == pytest.approx(cli_mean, rel=1e-4)
    total = layers["direct"] + layers["rest"]
    assert np.abs(total - layers[""]).max() < 1e-4 * max(1.0, layers[""].max())


def test_f12_renders_the_glass_scene_with_layers_as_passes(addon, workdir):
    """Plane, glass sphere, spot light: the engine renders (SPPM: the spot's caustic through
    the glass), and the beauty and the layers come back as render passes, non-black and
    finite, equal to the EXR pathspace wrote (rows in Blender's order)."""
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.integrator = 'sppm'
    st.samples = 8
    st.work_dir = os.path.join(workdir, "work")
    bpy.ops.pathspace.layer_add(name="caustic", expression="C <R D> <T S>+ L", syntax="lpe")
    bpy.ops.pathspace.layer_add(name="direct", expression="L D E", syntax="heckbert")
    t0 = time.monotonic()
    got = scenes.render_exr(scene, os.path.join(workdir, "f12.exr"), multilayer=True)
    print(f"F12 {time.monotonic() - t0:.2f} s")
    last = addon.engine.LAST
    assert last["returncode"] == 0, last.get("stderr")
    assert "--layer" in last["args"] and "caustic=lpe:C <R D> <T S>+ L" in last["args"]
    assert {"", "caustic", "direct"} <= set(got)
    for name in ("", "caustic", "direct"):
        img = got[name]
        assert img.shape == (48, 64, 3)
        assert np.isfinite(img).all(), name
        assert img.max() > 0.0, f"{name} is black"
    # The passes hold exactly what pathspace wrote.
    raw = addon.exr.layers(last["output"])
    for name in ("", "caustic", "direct"):
        np.testing.assert_array_equal(got[name], raw[name])
    # The caustic under the sphere is bright compared with the direct light around it.
    assert got["caustic"].max() > 0.5 * got["direct"].max()


def _mean_ratio(plain, linked, mask):
    a = scenes.luminance(plain[""])[mask].mean()
    b = scenes.luminance(linked[""])[mask].mean()
    return a / b, a, b


@pytest.mark.parametrize("kind", ["shadow", "light"])
def test_linking_matches_cycles(addon, workdir, kind):
    """tools/blender/shadowlink.py through the add-on: Cycles with and without shadow linking
    (the ball excluded as a blocker of the key light), and the same Blender scenes rendered by
    the pathspace engine, where the linking becomes a shadow_link preset: the floor under the
    ball (plain / linked mean luminance) agrees within 5%. Likewise light linking (the ball
    excluded as a receiver: a light_link preset), on the ball."""
    w, h = 128, 96
    mask = scenes.floor_under_ball(w, h) if kind == "shadow" else scenes.ball_pixels(w, h)
    assert mask.sum() > 300
    res = {}
    for engine in ("cycles", "pathspace"):
        for link in (False, True):
            scene = new_scene()
            scenes.shadow_scene(scene, link, size=(w, h), kind=kind)
            if engine == "cycles":
                scenes.cycles(scene, samples=64)
            else:
                scene.render.engine = 'PATHSPACE'
                st = scene.pathspace
                st.integrator, st.samples, st.max_depth = 'pt', 64, 9
                st.work_dir = os.path.join(workdir, f"work-{link}")
            t0 = time.monotonic()
            res[engine, link] = scenes.render_exr(scene, os.path.join(workdir, f"{engine}-{link}.exr"))
            print(f"{engine} link={link}: {time.monotonic() - t0:.1f} s")
            if engine == "pathspace":
                doc = addon.engine.LAST["document"]
                if link:
                    edits = json.load(open(doc))["edits"]
                    assert [e["type"] for e in edits] == [f"{kind}_link"]
                    assert (edits[0]["light"], edits[0]["object"]) == ("key", "ball")
                else:
                    assert doc is None
    rc, pc, lc = _mean_ratio(res["cycles", False], res["cycles", True], mask)
    rp, pp, lp = _mean_ratio(res["pathspace", False], res["pathspace", True], mask)
    region = "floor under the ball" if kind == "shadow" else "ball"
    print(f"{kind} link, {region}, plain / linked: Cycles {pc:.4f} / {lc:.4f} = {rc:.4f}; "
          f"pathspace {pp:.4f} / {lp:.4f} = {rp:.4f}; ratio of ratios {rp / rc:.4f}")
    if kind == "shadow":
        assert lp > 1.5 * pp, "the shadow link did not light the shadow"
    else:
        assert lp < 0.5 * pp, "the light link did not darken the ball"
    assert abs(rp / rc - 1) < 0.05


def _edit_scene(addon, workdir):
    scene = new_scene()
    floor, ball, spot = scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.integrator, st.samples = 'pt', 4
    st.work_dir = os.path.join(workdir, "work")
    scene.render.fps = 24
    # A keyframed colour edit on the floor's direct light, and Blender light linking: the
    # spot does not light the ball.
    bpy.ops.pathspace.edit_add(kind='color', filter="L D_floor E", name="warm floor")
    item = st.edits[0]
    item.color_scale = (1.0, 1.0, 1.0)
    scene.keyframe_insert(data_path=item.path_from_id("color_scale"), frame=1)
    item.color_scale = (2.0, 1.0, 0.5)
    scene.keyframe_insert(data_path=item.path_from_id("color_scale"), frame=25)
    # Linear keys are written as they are (Bezier ones are sampled at every frame).
    for fc in addon.edits._fcurves(scene, item.path_from_id("color_scale")):
        for kp in fc.keyframe_points:
            kp.interpolation = 'LINEAR'
    recv = bpy.data.collections.new("spot-receivers")
    recv.objects.link(ball)
    spot.light_linking.receiver_collection = recv
    recv.collection_objects[0].light_linking.link_state = 'EXCLUDE'
    return scene


def test_exported_scene_and_document_render_identically_through_the_cli(addon, workdir):
    """The engine's render, the same command rerun, and the Export operator's files rendered
    by the CLI give byte-identical EXRs; the exported files are byte-identical too."""
    scene = _edit_scene(addon, workdir)
    scene.frame_set(13)
    bpy.ops.pathspace.layer_add(name="direct", expression="L D E", syntax="heckbert")
    scenes.render_exr(scene, os.path.join(workdir, "f12.exr"), multilayer=True)
    last = addon.engine.LAST
    assert last["returncode"] == 0, last.get("stderr")
    doc = json.load(open(last["document"]))
    kinds = [e["type"] for e in doc["edits"]]
    assert kinds == ["color", "light_link"], kinds
    track = doc["edits"][0]["scale"]
    assert [k["t"] for k in track["keys"]] == [pytest.approx(1 / 24), pytest.approx(25 / 24)]
    assert "--frame" in last["args"] and last["args"][last["args"].index("--frame") + 1] == "13"
    # Rerun the engine's command line: identical bytes.
    again = os.path.join(workdir, "again.exr")
    args = list(last["args"])
    args[args.index("-o") + 1] = again
    i = args.index("--preview")
    del args[i:i + 2]
    subprocess.run(args, check=True, cwd=last["dir"])
    assert filecmp.cmp(again, last["output"], shallow=False)
    # Export with the operator into another folder: the same files, the same image.
    other = os.path.join(workdir, "exported")
    assert bpy.ops.pathspace.export(directory=other) == {'FINISHED'}
    for f in ["scene.xml", "scene.edits.json"] + [os.path.join("meshes", m) for m in
                                                 os.listdir(os.path.join(last["dir"], "meshes"))]:
        assert filecmp.cmp(os.path.join(other, f), os.path.join(last["dir"], f), shallow=False), f
    out = os.path.join(other, "cli.exr")
    fps = scene.render.fps / scene.render.fps_base
    subprocess.run([pathspace_binary(), "render", "scene.xml", "-q", "--integrator", "pt",
                    "--spp", "4", "--max-depth", "9", "--width", "64", "--height", "48",
                    "--seed", "0", "--layer", "direct=L D E", "--edits", "scene.edits.json",
                    "--frame", "13", "--fps", repr(float(fps)), "-o", out], check=True, cwd=other)
    assert filecmp.cmp(out, last["output"], shallow=False)
    # PNG too, at another seed, two runs.
    pngs = []
    for k in range(2):
        p = os.path.join(other, f"cli{k}.png")
        subprocess.run([pathspace_binary(), "render", "scene.xml", "-q", "--spp", "2", "--seed", "7",
                        "--edits", "scene.edits.json", "--time", "0.5", "-o", p], check=True, cwd=other)
        pngs.append(p)
    assert filecmp.cmp(*pngs, shallow=False)


def test_edits_keyframes_round_trip_through_the_document(addon, workdir):
    """Tracks load as Blender keyframes, and save back as the same tracks; the render at a
    frame evaluates the colour edit at that frame's time."""
    scene = _edit_scene(addon, workdir)
    doc = addon.edits.document(scene)
    keys = doc["edits"][0]["scale"]["keys"]
    assert [k["t"] for k in keys] == [pytest.approx(1 / 24), pytest.approx(25 / 24)]
    assert keys[1]["v"] == [2.0, 1.0, 0.5]
    # A saved document beside the .blend, loaded into a fresh scene.
    blend = os.path.join(workdir, "shot.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    assert addon.edits.doc_path() == os.path.join(workdir, "shot.edits.json")
    assert bpy.ops.pathspace.edits_save() == {'FINISHED'}
    saved = json.load(open(os.path.join(workdir, "shot.edits.json")))
    assert saved == json.loads(json.dumps(doc))
    # Re-opening the .blend with the stack emptied: load_post reads the document.
    scene.pathspace.edits.clear()
    bpy.ops.wm.save_mainfile()
    bpy.ops.wm.open_mainfile(filepath=blend)
    scene = bpy.context.scene
    st = scene.pathspace
    assert len(st.edits) == 1 and st.edits[0].name == "warm floor"
    scene.frame_set(13)
    assert tuple(st.edits[0].color_scale) == pytest.approx((1.5, 1.0, 0.75), abs=1e-4)
    assert addon.edits.document(scene) == saved
    # Smooth tracks become Bezier keys; extra fields survive.
    d = {"version": 1, "regions": {"P": {"type": "sphere", "center": [0, 0, 0], "radius": 0.5}},
         "edits": [{"type": "retarget", "name": "move", "filter": "L_spot S+ X_floor@P",
                    "region": "P", "anchor": [0, 0, 0],
                    "transform": {"translate": {"keys": [{"t": 0, "v": [0, 0, 0]},
                                                         {"t": 1, "v": [0.5, 0, 0]}],
                                                "interp": "smooth"}}}]}
    addon.edits.load_document(scene, d)
    assert not addon.edits._fcurves(scene, 'pathspace.edits[0].color_scale')  # old curves gone
    assert len(addon.edits._fcurves(scene, 'pathspace.edits[0].translate')) == 3
    scene.frame_set(12)
    assert st.edits[0].translate[0] == pytest.approx(0.25, abs=0.02)
    out = addon.edits.document(scene)["edits"][0]
    assert out["anchor"] == [0, 0, 0] and out["region"] == "P"
    assert len(out["transform"]["translate"]["keys"]) == scene.frame_end - scene.frame_start + 1


def test_light_linking_collections_become_presets(addon, workdir):
    """Include entries cut every other object off the light; exclude entries only themselves;
    child collections pass their state on."""
    scene = new_scene()
    floor, ball, spot = scenes.glass_scene(scene)
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(1.5, 0, 0.25))
    cube = bpy.context.object
    cube.name = "box.001"
    recv = bpy.data.collections.new("recv")
    recv.objects.link(ball)
    spot.light_linking.receiver_collection = recv
    recv.collection_objects[0].light_linking.link_state = 'INCLUDE'
    blk = bpy.data.collections.new("blk")
    child = bpy.data.collections.new("blk-child")
    blk.children.link(child)
    child.objects.link(cube)
    blk.collection_children[0].light_linking.link_state = 'EXCLUDE'
    spot.light_linking.blocker_collection = blk
    ex = addon.export.export(bpy.context.evaluated_depsgraph_get(), workdir)
    presets = addon.export.link_presets(scene, ex)
    pairs = sorted((p["type"], p["light"], p["object"]) for p in presets)
    assert pairs == [("light_link", "spot", "box.001"), ("light_link", "spot", "floor"),
                     ("shadow_link", "spot", "box.001")]
    # The CLI accepts them (names as exported).
    path = os.path.join(workdir, "scene.edits.json")
    addon.edits.write(path, {"version": 1, "edits": presets})
    subprocess.run([pathspace_binary(), "render", ex.path, "-q", "--spp", "1", "--width", "16",
                    "--height", "12", "--edits", path, "-o", os.path.join(workdir, "l.png")],
                   check=True)


def test_inspect_ranks_the_caustic_and_makes_edits(addon, workdir):
    """Inspect around the 3D cursor on the floor under the glass ball: the spot's caustic
    through the ball ranks with a description; make-edit buttons add a layer, a retarget with
    the selection as its region, a colour edit and a light link; the result renders."""
    scene = new_scene()
    floor, ball, spot = scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.work_dir = os.path.join(workdir, "work")
    st.inspect_selection = 'CURSOR'
    st.inspect_iterations = 8
    st.inspect_scale = 100
    # Where the caustic lands: below the ball, on the line from the spot through its centre.
    s, c = np.array(spot.location), scenes.BALL_C
    t = s[2] / (s[2] - c[2])
    scene.cursor.location = tuple(s + t * (c - s) * 1.0)
    scene.cursor.location.z = 0.0
    st.inspect_radius = 0.3
    assert bpy.ops.pathspace.inspect() == {'FINISHED'}
    res = st.inspect_results
    assert len(res) > 0
    exprs = [r.expression for r in res]
    print("\n".join(f"{r.rank}. {r.share:.3f} {r.expression}  # {r.description}" for r in res))
    caustic = 0
    assert res[0].expression == "L_spot S^T_ball S^T_ball X_floor@P", exprs
    assert res[0].share > 0.5 and res[0].rank == 1
    assert "caustic" in res[0].description
    assert all(r.description for r in res)
    region = json.loads(st.inspect_region)
    assert region["type"] == "sphere"
    for kind in ('LAYER', 'RETARGET', 'COLOR'):
        assert bpy.ops.pathspace.make_edit(kind=kind, index=caustic) == {'FINISHED'}
    assert bpy.ops.pathspace.make_edit(kind='LIGHT_LINK', index=caustic) == {'FINISHED'}
    kinds = [e.kind for e in st.edits]
    assert kinds == ['retarget', 'color', 'light_link']
    assert (st.edits[2].light, st.edits[2].object) == ("spot", "ball")
    st.edits[2].enabled = False
    assert st.edits[0].region == "P" and "@P" in st.edits[0].filter
    assert st.layers[-1].syntax == 'heckbert' and "@" not in st.layers[-1].expression
    st.edits[0].translate = (0.3, 0.0, 0.0)
    # Object selection: the ball's bounds.
    st.inspect_selection = 'OBJECT'
    bpy.context.view_layer.objects.active = floor
    assert bpy.ops.pathspace.inspect() == {'FINISHED'}
    assert len(st.inspect_results) > 0
    # The scene with the new edits and layer renders.
    st.integrator, st.samples = 'sppm', 2
    got = scenes.render_exr(scene, os.path.join(workdir, "edited.exr"), multilayer=True)
    assert addon.engine.LAST["returncode"] == 0, addon.engine.LAST.get("stderr")
    assert np.isfinite(got[""]).all() and got[""].max() > 0
    doc = json.load(open(addon.engine.LAST["document"]))
    assert doc["regions"]["P"]["type"] == "sphere"
    assert doc["edits"][0]["transform"]["translate"] == [0.3, 0.0, 0.0]


def test_f12_is_progressive_and_stops_at_the_time_limit(addon, workdir):
    """A long render shows pathspace's preview PNGs in the render result while it runs, and
    a time limit ends it with the image so far (exit code 0)."""
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.samples, st.time_limit = 1000000, 2.5
    st.work_dir = os.path.join(workdir, "work")
    t0 = time.monotonic()
    got = scenes.render_exr(scene, os.path.join(workdir, "long.exr"))
    took = time.monotonic() - t0
    last = addon.engine.LAST
    assert last["returncode"] == 0, last["stderr"]
    assert "time limit reached" in last["stderr"]
    assert last["previews"] >= 2, last["previews"]
    assert 2.0 < took < 10.0
    assert got[""].max() > 0


def test_the_viewport_render_runs_from_the_view(addon, workdir):
    """The viewport path without a GPU: the view from a 3D view's matrices, a reduced-size
    pathspace render writing its preview, read back as linear pixels."""
    import math
    from mathutils import Matrix
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.preview_samples, st.preview_scale = 4, '4'
    bpy.context.view_layer.update()
    cam = scene.camera
    fov_y = math.radians(30)
    proj = Matrix.Identity(4)
    proj[1][1] = 1 / math.tan(fov_y / 2)
    proj[0][0] = proj[1][1] * 300 / 400

    class NS:
        def __init__(self, **kw):
            self.__dict__.update(kw)
    ctx = NS(region=NS(width=400, height=300),
             region_data=NS(view_matrix=cam.matrix_world.inverted(), window_matrix=proj,
                            is_perspective=True),
             space_data=NS(clip_start=0.05, clip_end=100.0))
    vp = addon.engine.Viewport()
    try:
        vp.restart(ctx, bpy.context.evaluated_depsgraph_get())
        assert vp.proc.wait(timeout=60) == 0, vp.proc.stderr
        assert os.path.exists(vp.preview)
        px = addon.engine.load_png_linear(vp.preview)
        assert px.shape == (75, 100, 4)
        assert px[..., :3].max() > 0
        xml = open(os.path.join(vp.dir, "scene.xml")).read()
        assert '<float name="fov" value="30"/>' in xml and 'value="y"' in xml
        assert vp.active()
    finally:
        vp.close()


def test_integrators_come_from_the_binary(addon):
    offered = addon.cli.integrators()
    assert {"pt", "lt", "sppm"} <= set(offered)


def test_escape_stops_pathspace_and_keeps_the_image_so_far(addon, workdir, monkeypatch):
    """Escape (the engine's test_break) stops pathspace with SIGINT: it writes the image
    rendered so far, which comes back as the render result."""
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.samples = 1000000
    st.work_dir = os.path.join(workdir, "work")
    t0 = time.monotonic()
    monkeypatch.setattr(addon.engine, "test_break", lambda engine: time.monotonic() - t0 > 1.5)
    got = scenes.render_exr(scene, os.path.join(workdir, "stopped.exr"))
    took = time.monotonic() - t0
    last = addon.engine.LAST
    assert last["stopped"] and last["returncode"] == 1, last["stderr"]
    assert "interrupted" in last["stderr"]
    assert took < 10.0
    assert got[""].max() > 0


def test_a_bad_edit_is_reported_with_its_json_path(addon, workdir):
    """pathspace's error line (the document's JSON path) becomes the render's error."""
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.work_dir = os.path.join(workdir, "work")
    bpy.ops.pathspace.edit_add(kind='color', filter="L D_flor E")
    with pytest.raises(RuntimeError, match=r"edits\[0\]\.filter.*unknown object 'flor'"):
        scenes.render_exr(scene, os.path.join(workdir, "bad.exr"))


def test_without_keep_files_the_work_folder_is_cleaned(addon, workdir):
    scene = new_scene()
    scenes.glass_scene(scene)
    scene.render.engine = 'PATHSPACE'
    st = scene.pathspace
    st.samples = 2
    st.work_dir = os.path.join(workdir, "work")
    prefs = bpy.context.preferences.addons["bl_ext.user_default.pathspace"].preferences
    prefs.keep_files = False
    try:
        got = scenes.render_exr(scene, os.path.join(workdir, "clean.exr"))
    finally:
        prefs.keep_files = True
    assert got[""].max() > 0
    assert os.listdir(st.work_dir) == []


def test_keyframed_edits_animate_the_render(addon, workdir):
    """The colour edit on `L D_floor E`, keyed from (1, 1, 1) at frame 1 to (2, 1, 0.5) at
    frame 25, renders through `--frame N --fps 24`: the red / blue ratio of the lit pixels at
    frames 13 and 25 is what frame 1's image and its `L D_floor E` layer predict for the keyed
    scale (1.5, 1, 0.75) and (2, 1, 0.5), within 3%."""
    scene = _edit_scene(addon, workdir)
    scene.pathspace.export_links = False
    bpy.ops.pathspace.layer_add(name="direct", expression="L D_floor E", syntax="heckbert")
    got = {}
    for frame in (1, 13, 25):
        scene.frame_set(frame)
        got[frame] = scenes.render_exr(scene, os.path.join(workdir, f"f{frame}.exr"), multilayer=True)
        args = addon.engine.LAST["args"]
        assert addon.engine.LAST["returncode"] == 0, addon.engine.LAST["stderr"]
        assert args[args.index("--frame") + 1] == str(frame)
    lit = scenes.luminance(got[1][""]) > 0.05
    beauty, direct = got[1][""][lit].sum(0), got[1]["direct"][lit].sum(0)
    for frame, scale in ((13, (1.5, 1.0, 0.75)), (25, (2.0, 1.0, 0.5))):
        predicted = [scale[c] * direct[c] + beauty[c] - direct[c] for c in range(3)]
        measured = got[frame][""][lit].sum(0)
        r_pred, r_meas = predicted[0] / predicted[2], measured[0] / measured[2]
        print(f"frame {frame}: red / blue {r_meas:.4f}, predicted {r_pred:.4f}")
        assert r_meas == pytest.approx(r_pred, rel=0.03)
        assert r_meas > 1.5
