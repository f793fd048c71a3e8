"""Time Mitsuba 3's path tracer on a scene, for the speed comparison in the README.

Usage: python3 bench/mitsuba_speed.py SCENE.xml [--spp N] [--threads N] [--variants a,b]
Prints one JSON line per variant: samples per second of mi.render after a warm-up render.
Needs `pip install mitsuba==3.9.1`; llvm_ad_rgb needs LLVM 19 (DRJIT_LIBLLVM_PATH).
"""
import argparse, json, subprocess, sys, time

def run_variant(scene, variant, spp, threads, max_depth):
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(variant)
    dr.set_thread_count(threads)
    s = mi.load_file(scene, max_depth=max_depth)
    params = s.sensors()[0].film().size()
    w, h = int(params[0]), int(params[1])
    img = mi.render(s, spp=spp, seed=1)  # warm-up (JIT compilation for llvm)
    dr.eval(img); dr.sync_thread()
    t0 = time.perf_counter()
    img = mi.render(s, spp=spp, seed=2)
    dr.eval(img); dr.sync_thread()
    dt = time.perf_counter() - t0
    return {"variant": variant, "spp": spp, "threads": threads, "width": w, "height": h,
            "seconds": dt, "samples_per_s": w * h * spp / dt}

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--variants", default="llvm_ad_rgb,scalar_rgb")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(run_variant(a.scene, a.one, a.spp, a.threads, a.max_depth)))
        sys.exit(0)
    for v in a.variants.split(","):
        # One process per variant: Dr.Jit keeps per-variant state.
        subprocess.run([sys.executable, __file__, a.scene, "--spp", str(a.spp), "--threads", str(a.threads),
                        "--max-depth", str(a.max_depth), "--one", v], check=True)
