"""The Python API itself: scene parameters, errors, edit documents, images, the GIL."""

import threading

import numpy as np
import pytest

import pathspace
from conftest import EDITS, ROOT, SCENE


def test_load_sets_scene_parameters():
    scene = pathspace.load(SCENE, width=64, height=32, spp=5)
    assert scene.size == (64, 32)
    assert scene.spp == 5
    assert "glass_bunny" in scene.objects
    assert scene.files[0] == SCENE


def test_load_reads_gltf_at_a_time_and_camera():
    mug = ROOT / "scenes" / "gallery" / "mug.gltf"
    before, after = pathspace.load(mug), pathspace.load(mug, time=1.8)
    assert before.objects == after.objects and "glass_ball" in before.objects
    render = lambda s: pathspace.Session(s, integrator="pt", width=32, height=24, seed=3)
    a, b = render(before), render(after)
    a.iterate(2)
    b.iterate(2)
    assert not np.array_equal(a.image(), b.image()), "the mug shatters by t = 1.8"
    pathspace.load(mug, camera="camera")
    with pytest.raises(pathspace.Error, match="--camera side"):
        pathspace.load(mug, camera="side")
    with pytest.raises(pathspace.Error, match="no parameters"):
        pathspace.load(mug, spp=4)


def test_bad_input_raises_pathspace_errors(scene, tmp_path):
    with pytest.raises(pathspace.Error, match="no-such.xml"):
        pathspace.load(tmp_path / "no-such.xml")
    with pytest.raises(pathspace.Error, match="integrator 'mlt'"):
        pathspace.Session(scene, integrator="mlt")
    with pytest.raises(pathspace.Error, match="layers: bad="):
        pathspace.Session(scene, layers={"bad": "L X_nonexistent E"})
    with pytest.raises(pathspace.Error, match="expected sphere, box or stroke"):
        pathspace.inspect(scene, "cone:0,0,0,1")
    with pytest.raises(pathspace.Error, match="nothing lands in the selection"):
        pathspace.inspect(scene, "sphere:0,100,0,0.1", width=16, height=12, iterations=1)
    assert issubclass(pathspace.Error, ValueError)


def test_edit_documents_change_save_and_load(scene, tmp_path):
    doc = pathspace.EditDocument.load(scene, EDITS)
    assert len(doc) == 3 and sorted(doc.regions) == ["B", "P"]
    assert doc.edits[1] == "warm caustics"
    d = doc.to_dict()
    d["edits"][1]["scale"] = [0.5, 0.5, 2.0]
    doc.update(d)
    doc.set_enabled("move the bunny's caustic", False)
    doc.remove(-1)
    path = tmp_path / "changed.edits.json"
    doc.save(path)
    again = pathspace.EditDocument.load(scene, path)
    assert again.to_dict() == doc.to_dict()
    assert again.edits == ["move the bunny's caustic", "warm caustics"]
    assert not again.is_enabled(0) and again.is_enabled("warm caustics")
    assert again.to_dict()["edits"][1]["scale"] == [0.5, 0.5, 2.0]
    # A bad change names its JSON path and leaves the document as it was.
    d["edits"][1]["scale"] = "red"
    with pytest.raises(pathspace.Error, match=r"edits\[1\]\.scale"):
        doc.update(d)
    assert doc.to_dict() == again.to_dict()
    with pytest.raises(KeyError):
        doc.set_enabled("no such edit", True)


def test_disabled_edits_render_as_no_edits(scene):
    doc = pathspace.EditDocument.load(scene, EDITS)
    for name in doc.edits:
        doc.set_enabled(name, False)
    images = []
    for edits in (doc, None):
        s = pathspace.Session(scene, integrator="sppm", width=24, height=18, edits=edits)
        s.iterate(2)
        images.append(s.image())
    assert np.array_equal(*images)


def test_set_time_and_set_edits_restart(scene):
    s = pathspace.Session(scene, integrator="sppm", width=24, height=18, edits=str(EDITS))
    s.iterate(2)
    at0 = s.image()
    s.set_time(1.0)
    assert (s.iterations, s.time) == (0, 1.0)
    s.iterate(2)
    assert not np.array_equal(s.image(), at0)
    s.set_edits(None)
    assert s.iterations == 0


def test_images_round_trip_through_exr(tmp_path):
    rng = np.random.default_rng(3)
    beauty = rng.random((5, 7, 3), dtype=np.float32)
    layer = rng.random((5, 7, 3), dtype=np.float32)
    path = tmp_path / "t.exr"
    pathspace.write_image(path, beauty, {"glow": layer})
    assert np.array_equal(pathspace.read_exr(path), beauty)
    assert np.array_equal(pathspace.read_exr(path, layer="glow"), layer)
    with pytest.raises(pathspace.Error, match=r"shape \(height, width, 3\)"):
        pathspace.write_image(path, beauty[:, :, :2])


def test_rendering_releases_the_gil(scene):
    # While the worker renders, the session is borrowed: this thread can only see that if the
    # worker let go of the GIL in the middle of iterate().
    s = pathspace.Session(scene, width=32, height=24)
    worker = threading.Thread(target=s.iterate, args=(64,))
    saw_rendering = False
    worker.start()
    while worker.is_alive() and not saw_rendering:
        try:
            s.iterations
        except RuntimeError:
            saw_rendering = True
    worker.join()
    assert saw_rendering
    assert s.iterations == 64
