#!/usr/bin/env bash
# Renders the gallery's before/after images (docs/gallery.md) with the CLI: SPPM, each edit
# document at the times its edits reach their keys. Usage: scenes/gallery/render.sh [ITERATIONS]
set -euo pipefail
cd "$(dirname "$0")/../.."
its=${1:-128}
out=docs/gallery
mkdir -p "$out"
pathspace=${PATHSPACE:-target/release/pathspace}
[ -x "$pathspace" ] || cargo build --release -p pathspace-cli
r() { # scene output [render options...] (scene: a file in scenes/gallery, .xml if bare)
  local scene=$1 png=$2; shift 2
  [[ $scene == *.* ]] || scene=$scene.xml
  "$pathspace" render "scenes/gallery/$scene" --integrator sppm --iterations "$its" -q \
    -o "$out/$png.png" "$@"
}
r buddha buddha-before -D width=320 -D height=240
r buddha buddha-after -D width=320 -D height=240 --edits scenes/gallery/buddha.edits.json
r bendy-mirror bendy-mirror-before -D width=320 -D height=240
r bendy-mirror bendy-mirror-after -D width=320 -D height=240 --edits scenes/gallery/bendy-mirror.edits.json
r bunny bunny-before -D width=320 -D height=240
r bunny bunny-after -D width=320 -D height=240 --edits scenes/gallery/bunny.edits.json
for t in 0 1 2 3; do
  r sphere-box "sphere-box-t$t" -D width=240 -D height=240 \
    --edits scenes/gallery/sphere-box.edits.json --time "$t"
done
# Fig. 9: the mug before, with the caustic thrown onto it, mid-shatter and after (the glTF
# animation runs from 1 s to 1.6 s).
r mug.gltf mug-before --width 320 --height 240
for t in 0 1.3 1.8; do
  r mug.gltf "mug-t$t" --width 320 --height 240 --edits scenes/gallery/mug.edits.json --time "$t"
done
