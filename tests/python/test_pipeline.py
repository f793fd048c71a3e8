"""The pipeline files as other tools read them: every channel and attribute of a pathspace EXR
through the OpenEXR Python bindings, and the Open Job Description template validated and run
locally with openjd-cli, its frames byte-identical to one `--frames 1..4` run."""

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import OpenEXR
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Absolute, since the Slurm and OpenJD tests run it from another working directory.
BIN = pathlib.Path(
    os.environ.get("PATHSPACE_BIN", ROOT / "target" / "debug" / "pathspace")).resolve()
OPENJD = pathlib.Path(sys.executable).with_name("openjd")
SCENE = ROOT / "scenes" / "cornell-box.xml"
EDITS = ROOT / "docs" / "examples" / "cornell-box.edits.json"
SMALL = ["--spp", "2", "--width", "24", "--height", "18", "--fps", "2"]

pytestmark = pytest.mark.skipif(not BIN.exists(), reason=f"{BIN} not built")


def render(*args):
    subprocess.run([str(BIN), "render", *map(str, args)], check=True, capture_output=True)


def test_openexr_reads_every_channel_and_attribute(tmp_path):
    out = tmp_path / "beauty.exr"
    render(SCENE, *SMALL, "--layer", "direct=L D E", "--layer", "caustics=L S+ X E",
           "--half", "--exr-compression", "piz", "-o", out)
    f = OpenEXR.File(str(out), separate_channels=True)
    header, channels = f.header(), f.channels()
    assert sorted(channels) == sorted(
        c + s for c in ["", "direct.", "caustics."] for s in "RGBA")
    for name, ch in channels.items():
        assert ch.pixels.shape == (18, 24), name
        assert ch.pixels.dtype == np.float16, name
        assert np.isfinite(ch.pixels).all(), name
    # Coverage of 2 samples per pixel; the box fills the middle of the view.
    alpha = channels["A"].pixels
    assert set(np.unique(alpha)) <= {0.0, 0.5, 1.0}
    assert (alpha[5:13, 5:19] == 1).all()
    assert channels["R"].pixels.max() > 0
    assert header["compression"] == OpenEXR.PIZ_COMPRESSION
    assert header["lineOrder"] == OpenEXR.INCREASING_Y
    assert header["type"] == OpenEXR.scanlineimage
    np.testing.assert_allclose(
        header["chromaticities"], (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290),
        rtol=1e-6)
    assert header["pathspace/layer/direct"] == "L D E"
    assert header["pathspace/layer/caustics"] == "L S+ X E"
    assert header["pathspace/scene"] == str(SCENE)
    assert "integrator=pt" in header["pathspace/settings"]


def test_a_tile_has_its_data_window(tmp_path):
    out = tmp_path / "tile.exr"
    render(SCENE, *SMALL, "--pixel-bounds", "4,2,20,9", "-o", out)
    header = OpenEXR.File(str(out)).header()
    assert [list(v) for v in header["displayWindow"]] == [[0, 0], [23, 17]]
    assert [list(v) for v in header["dataWindow"]] == [[4, 2], [19, 8]]


@pytest.mark.skipif(not OPENJD.exists(), reason="openjd-cli not installed")
def test_openjd_template_validates_and_runs_frames_1_to_4(tmp_path):
    template = ROOT / "farm" / "openjd" / "pathspace-frames.yaml"
    subprocess.run([str(OPENJD), "check", str(template), "--extensions", "TASK_CHUNKING"],
                   check=True)
    (tmp_path / "farm").mkdir()
    run = subprocess.run(
        [str(OPENJD), "run", str(template), "--extensions", "TASK_CHUNKING",
         "-p", f"Scene={SCENE}", "-p", f"Edits={EDITS}", "-p", "Frames=1-4",
         "-p", "ChunkSize=3", "-p", f"Output={tmp_path / 'farm' / 'shot_####.exr'}",
         "-p", f"Pathspace={BIN}", "-p", "Spp=2",
         "-p", "ExtraArgs=--width 24 --height 18 --fps 2"],
        capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Chunks run: 2" in run.stdout, run.stdout
    assert "openjd_progress: 100" in run.stdout, run.stdout
    render(SCENE, "--edits", EDITS, *SMALL, "--frames", "1..4", "-q",
           "-o", tmp_path / "one_####.exr")
    for n in range(1, 5):
        farm = (tmp_path / "farm" / f"shot_{n:04}.exr").read_bytes()
        assert farm == (tmp_path / f"one_{n:04}.exr").read_bytes(), f"frame {n}"


@pytest.mark.skipif(shutil.which("sbatch") is None or os.environ.get("PATHSPACE_SLURM") != "1",
                    reason="no one-node Slurm cluster (set PATHSPACE_SLURM=1 where one runs)")
def test_slurm_array_on_a_cluster(tmp_path):
    script = ROOT / "farm" / "slurm" / "pathspace-array.sh"
    env = dict(os.environ, SCENE=str(SCENE), EDITS=str(EDITS), FRAMES="1-4", CHUNK="2",
               OUTPUT=str(tmp_path / "s_####.exr"), PATHSPACE=str(BIN),
               PATHSPACE_ARGS=" ".join(SMALL + ["-q"]))
    # --cpus-per-task=1 overrides the script's #SBATCH --cpus-per-task=8, which a small test
    # cluster (one node, a few CPUs) can never satisfy: the array would pend forever.
    subprocess.run(["sbatch", "--wait", "--array=0-1", "--cpus-per-task=1", "--export=ALL",
                    str(script)], check=True, env=env, cwd=tmp_path, timeout=600)
    render(SCENE, "--edits", EDITS, *SMALL, "--frames", "1..4", "-q",
           "-o", tmp_path / "one_####.exr")
    for n in range(1, 5):
        assert (tmp_path / f"s_{n:04}.exr").read_bytes() == \
            (tmp_path / f"one_{n:04}.exr").read_bytes()
