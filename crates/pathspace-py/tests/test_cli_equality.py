"""The bindings render and rank exactly what the CLI does at the same seed: bit for bit."""

import json

import numpy as np
import pytest

import pathspace
from conftest import EDITS, SCENE

SIZE = ["--width", 40, "--height", 30]


def cli_render(cli, tmp_path, *args):
    out = tmp_path / "cli.exr"
    cli("render", SCENE, *SIZE, *args, "-o", out)
    return out


def test_pt_with_edits_matches_the_cli(cli, scene, tmp_path):
    out = cli_render(cli, tmp_path, "--seed", 7, "--spp", 3, "--edits", EDITS, "--time", 1.5)
    # The spot's caustic is beyond a path tracer: the CLI's warning is a Python warning.
    with pytest.warns(UserWarning, match="pt cannot render"):
        s = pathspace.Session(scene, width=40, height=30, seed=7, edits=str(EDITS), time=1.5)
    assert s.iterate(3) == 3
    assert np.array_equal(s.image(), pathspace.read_exr(out))


def test_scene_parameters_are_the_clis_defines(cli, tmp_path):
    out = cli_render(cli, tmp_path, "-D", "max_depth=2", "--spp", 1)
    scene = pathspace.load(SCENE, max_depth=2)
    s = pathspace.Session(scene, width=40, height=30)
    s.iterate()
    assert np.array_equal(s.image(), pathspace.read_exr(out))


def test_sppm_with_an_edit_document_matches_the_cli(cli, scene, tmp_path):
    doc = pathspace.EditDocument.load(scene, EDITS)
    out = cli_render(
        cli, tmp_path, "--integrator", "sppm", "--iterations", 3, "--seed", 2, "--edits", EDITS
    )
    s = pathspace.Session(scene, integrator="sppm", width=40, height=30, seed=2, edits=doc)
    s.iterate(3)
    image = s.image()
    assert np.array_equal(image, pathspace.read_exr(out))
    # The colour edit is applied: without the document the image differs.
    plain = pathspace.Session(scene, integrator="sppm", width=40, height=30, seed=2)
    plain.iterate(3)
    assert not np.array_equal(plain.image(), image)


def test_layers_match_the_cli(cli, scene, tmp_path):
    layers = {"caustics": "L S+ D E", "direct": "lpe:C D L"}
    args = [f"--layer={k}={v}" for k, v in layers.items()]
    out = cli_render(cli, tmp_path, "--integrator", "bdpt", "--spp", 2, *args)
    s = pathspace.Session(scene, integrator="bdpt", width=40, height=30, layers=layers)
    s.iterate(2)
    got = s.layers()
    assert list(got) == list(layers)
    assert np.array_equal(s.image(), pathspace.read_exr(out))
    for name in layers:
        assert got[name].any(), name
        assert np.array_equal(got[name], pathspace.read_exr(out, layer=name)), name


def test_inspect_ranks_as_the_cli_does(cli, scene):
    region = "sphere:-0.75,0,0.04,0.3"
    text = cli("inspect", SCENE, *SIZE, "--region", region, "--iterations", 4, "--json", "--top", 5)
    expected = json.loads(text)["entries"]
    got = pathspace.inspect(scene, region, width=40, height=30, iterations=4, top=5)
    assert len(got) == len(expected) > 1
    for e, g in zip(expected, got):
        assert (g.rank, g.expression, g.description) == (e["rank"], e["expression"], e["description"])
        assert (g.flux, g.share, g.photons, g.reliable) == (
            e["flux"],
            e["share"],
            e["photons"],
            e["reliable"],
        )
        assert g.flux_rgb == tuple(np.float32(e["flux_rgb"]))
        assert g.discrimination == e["discrimination"]
