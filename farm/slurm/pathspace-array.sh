#!/usr/bin/env bash
# A Slurm array job rendering a frame list with pathspace, one array task per chunk of frames.
#
# Submit (one task per chunk; the variables travel with --export):
#   N=$(pathspace frames "$FRAMES" --chunk-size "$CHUNK" --count)
#   sbatch --array=0-$((N - 1)) --export=ALL,SCENE=scene.xml,EDITS=shot.edits.json,FRAMES=1-100,CHUNK=10,OUTPUT=out/shot_####.exr \
#       farm/slurm/pathspace-array.sh
#
# Variables: SCENE (required), FRAMES (required; A..B or an OpenJD range such as 1-100 or
# 1,3,7-20:2), OUTPUT (required; its run of '#' becomes the frame number), EDITS (an edit
# document; required when FRAMES names more than one frame), CHUNK (frames per task, default 1),
# PATHSPACE (the binary, default `pathspace` on PATH), PATHSPACE_ARGS (more render arguments,
# split at spaces, e.g. "--spp 256 --integrator bdpt"). Threads: SLURM_CPUS_PER_TASK when set.
#SBATCH --job-name=pathspace
#SBATCH --cpus-per-task=8
#SBATCH --output=pathspace-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run as a Slurm array task (sbatch --array=...)}"
: "${SCENE:?set SCENE to the scene file}"
: "${FRAMES:?set FRAMES to the frame list}"
: "${OUTPUT:?set OUTPUT to the output name, e.g. out_####.exr}"
PATHSPACE=${PATHSPACE:-pathspace}
frames=$("$PATHSPACE" frames "$FRAMES" --chunk-size "${CHUNK:-1}" --chunk "$SLURM_ARRAY_TASK_ID")
args=(render "$SCENE" --frames "$frames" -o "$OUTPUT")
if [[ -n "${EDITS:-}" ]]; then
  args+=(--edits "$EDITS")
fi
if [[ -n "${SLURM_CPUS_PER_TASK:-}" ]]; then
  args+=(--threads "$SLURM_CPUS_PER_TASK")
fi
# Word splitting of PATHSPACE_ARGS is intended: it holds several arguments.
# shellcheck disable=SC2206
extra=(${PATHSPACE_ARGS:-})
echo "pathspace-array: task $SLURM_ARRAY_TASK_ID renders frames $frames" >&2
exec "$PATHSPACE" "${args[@]}" "${extra[@]}"
