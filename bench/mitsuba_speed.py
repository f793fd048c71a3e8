"""Time Mitsuba 3's path tracer on a scene, for the speed comparison in the README.

Usage: python3 bench/mitsuba_speed.py SCENE.xml [--spp N] [--threads N] [--variants a,b]
                                        [--llvm-width 8]
Prints one JSON line per variant: samples per second of mi.render after a warm-up render.
Needs `pip install mitsuba==3.9.1`; llvm_ad_rgb needs LLVM 19 (DRJIT_LIBLLVM_PATH).
Dr.Jit's LLVM backend compiles for the host CPU, 16 lanes wide where it has AVX-512;
`--llvm-width 8` makes it compile for AVX2 (Haswell, 8 lanes) instead, as on a CPU without
AVX-512, through Dr.Jit's C API (`jit_llvm_set_target`, which its Python module does not bind).
"""
import argparse, ctypes, json, os, subprocess, sys, time

# AVX2-class target: Haswell's features, every AVX-512 extension off.
AVX2_FEATURES = (b"+avx2,+fma,+f16c,+bmi,+bmi2,+lzcnt,+popcnt,+sse4.2,"
                 b"-avx512f,-avx512vl,-avx512dq,-avx512bw,-avx512cd")

def llvm_target(dr, width):
    """Set the LLVM backend's target to `width` lanes (8: AVX2); returns (cpu, lanes)."""
    lib = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
    cpu = getattr(lib, "_Z19jit_llvm_target_cpuv")
    cpu.restype = ctypes.c_char_p
    lanes = getattr(lib, "_Z21jit_llvm_vector_widthv")
    lanes.restype = ctypes.c_uint32
    if width:
        dr.eval(dr.llvm.Float(1.0))  # initialise the backend before retargeting it
        set_target = getattr(lib, "_Z19jit_llvm_set_targetPKcS0_j")
        set_target.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32]
        set_target(b"haswell", AVX2_FEATURES, 8)
    return cpu().decode(), lanes()

def run_variant(scene, variant, spp, threads, max_depth, llvm_width=0):
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(variant)
    target = llvm_target(dr, llvm_width) if variant.startswith("llvm") else None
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
    out = {"variant": variant, "spp": spp, "threads": threads, "width": w, "height": h,
           "seconds": dt, "samples_per_s": w * h * spp / dt}
    if target:
        out["llvm_cpu"], out["llvm_lanes"] = target
    return out

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--variants", default="llvm_ad_rgb,scalar_rgb")
    ap.add_argument("--llvm-width", type=int, default=0, help="8: compile for AVX2 (default: the host)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.llvm_width not in (0, 8):
        ap.error(f"--llvm-width {a.llvm_width}: expected 8 (AVX2), or 0 for the host's own")
    if a.one:
        print(json.dumps(run_variant(a.scene, a.one, a.spp, a.threads, a.max_depth, a.llvm_width)))
        sys.exit(0)
    for v in a.variants.split(","):
        # One process per variant: Dr.Jit keeps per-variant state.
        subprocess.run([sys.executable, __file__, a.scene, "--spp", str(a.spp), "--threads", str(a.threads),
                        "--max-depth", str(a.max_depth), "--llvm-width", str(a.llvm_width),
                        "--one", v], check=True)
