#!/usr/bin/env bash
# Instruction counts of the hot loops, for the README's Speed section: cachegrind on one
# thread counts instructions, which a shared machine's load does not change (wall-clock runs
# there differ by 10-40% from one minute to the next).
#
# Usage: bench/instructions.sh [pt|sppm|bvh|all]   (from the repository root; needs valgrind)
#   pt    the path tracer on Mitsuba's Cornell box (../shared/refs), 256², depth 8: the CLI at
#         8 and at 2 samples per pixel to PNG, the difference per sample (scene loading and
#         image writing cancel out; an EXR would add the coverage-alpha pass, which is not
#         timed)
#   sppm  the caustic box, 256², 50k photons, per iteration, for the configurations of
#         `sppm_phases` (no records; records; four retargets; four proxies): N=3 minus N=1
#         iterations, halved
#   bvh   the BVH benchmark's ray sets (primary, diffuse, shadow) on the bunny and the Buddha,
#         per ray: the `bvh_rays` example at N=3 minus N=1 passes, halved (building the tree
#         and the rays cancels out)
# Builds the release CLI and the examples first.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Address-space randomisation off where setarch can do it: memcpy's instruction count depends
# on the alignment of its buffers, which made the configurations with edits (which copy more)
# differ by about 1.5% from one run of the same binary to the next.
norandom=()
if setarch "$(uname -m)" -R true 2>/dev/null; then
    norandom=(setarch "$(uname -m)" -R)
fi

# Total instructions of one command on one thread.
count() {
    RAYON_NUM_THREADS=1 "${norandom[@]}" valgrind --tool=cachegrind --cache-sim=no \
        --cachegrind-out-file="$tmp/cg" "$@" >"$tmp/log" 2>&1 || {
        cat "$tmp/log" >&2
        exit 1
    }
    awk '/^summary:/ {print $2}' "$tmp/cg"
}

if [[ $what == pt || $what == all ]]; then
    scene=../shared/refs/scenes/cbox/scene.xml
    [[ -f $scene ]] || { echo "missing $scene" >&2; exit 1; }
    cargo build --release -q -p pathspace-cli
    pt() {
        count target/release/pathspace render "$scene" --integrator pt --spp "$1" \
            --max-depth 8 --threads 1 -o "$tmp/pt.png"
    }
    a=$(pt 2)
    b=$(pt 8)
    echo "pt cbox 256x256 depth 8: $(( (b - a) / (6 * 65536) )) instructions per sample"
fi

if [[ $what == sppm || $what == all ]]; then
    cargo build --release -q -p pathspace-render --example sppm_phases
    for cfg in "0 x" "1 x" "1 x 4" "1 x 4p"; do
        # shellcheck disable=SC2086 # the configuration is several arguments
        a=$(N=1 count target/release/examples/sppm_phases $cfg)
        # shellcheck disable=SC2086
        b=$(N=3 count target/release/examples/sppm_phases $cfg)
        echo "sppm caustic box, sppm_phases $cfg: $(( (b - a) / 2000000 )) M instructions per iteration"
    done
fi

if [[ $what == bvh || $what == all ]]; then
    cargo build --release -q -p pathspace-accel --example bvh_rays
    for mesh in stanford-bunny.obj happy-buddha-100k.obj; do
        for kind in primary diffuse shadow; do
            a=$(N=1 count target/release/examples/bvh_rays $mesh $kind)
            b=$(N=3 count target/release/examples/bvh_rays $mesh $kind)
            rays=$(N=1 target/release/examples/bvh_rays $mesh $kind | awk '{print $3}')
            echo "bvh $mesh $kind: $(( (b - a) / (2 * rays) )) instructions per ray"
        done
    done
fi
