"""Mitsuba 3 references for the principled BSDF and the envmap light (issue 16).

Writes, next to the scenes in crates/pathspace-render/tests/render/issue16/:
  sky-sun.exr                      the lat-long environment both scenes use
  NAME.ref.exr, NAME.ref2.exr      two renders with different seeds (their relMSE / 2 is the
                                   reference's own noise), NAME in {envmap-sun, principled}
  refs.json                        settings, seeds, mean luminance and that noise

Usage: python3 -m venv target/venv-mi && target/venv-mi/bin/pip install mitsuba==3.9.1 numpy
       target/venv-mi/bin/python tools/mitsuba/render_issue16_refs.py [SPP]
"""
import json
import os
import sys

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = os.path.join(os.path.dirname(__file__), "../../crates/pathspace-render/tests/render/issue16")
SPP = int(sys.argv[1]) if len(sys.argv) > 1 else 2048


def sky_sun(width=64, height=32):
    """A dim bluish sky, a darker ground half and a 3 x 2-texel sun 40 degrees above the horizon."""
    img = np.zeros((height, width, 3), dtype=np.float32)
    for i in range(height):
        v = (i + 0.0) / (height - 1)
        img[i, :] = [0.25, 0.35, 0.5] if v < 0.5 else [0.08, 0.07, 0.06]
    row = int(round((0.5 - 40.0 / 180.0) * (height - 1)))
    col = width // 4
    img[row:row + 2, col:col + 3] = [400.0, 350.0, 280.0]
    return img


def rel_mse(a, b):
    return float(np.mean((a - b) ** 2 / (b ** 2 + 1e-2)))


def lum(a):
    return float(np.mean(a @ np.array([0.212671, 0.715160, 0.072169], dtype=np.float32)))


def main():
    mi.Bitmap(sky_sun()).write(os.path.join(HERE, "sky-sun.exr"))
    info = {"mitsuba": mi.__version__, "variant": mi.variant(), "spp": SPP, "seeds": [1, 2]}
    for name in ["envmap-sun", "principled"]:
        scene = mi.load_file(os.path.join(HERE, name + ".xml"), spp=SPP)
        imgs = []
        for seed, suffix in [(1, ".ref.exr"), (2, ".ref2.exr")]:
            img = np.array(mi.render(scene, seed=seed), dtype=np.float32)
            mi.Bitmap(img).write(os.path.join(HERE, name + suffix))
            imgs.append(img)
        info[name] = {
            "mean_luminance": lum(imgs[0]),
            "ref_noise_rel_mse": rel_mse(imgs[1], imgs[0]) / 2.0,
        }
        print(name, info[name], flush=True)
    with open(os.path.join(HERE, "refs.json"), "w") as f:
        json.dump(info, f, indent=2)


if __name__ == "__main__":
    main()
