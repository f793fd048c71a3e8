#!/usr/bin/env bash
# Headless tests of the Blender add-on (blender/pathspace_addon), with Blender as a Python
# module: pip `bpy` 4.5 in a Python 3.11 virtual environment, created on first use (the bpy
# wheel is large, so this runs apart from .ci/run). Arguments go to pytest.
#
#   blender/run-tests.sh                 # builds the release CLI unless PATHSPACE_BIN is set
#   BPY_VENV=/path/to/venv PATHSPACE_BIN=target/release/pathspace blender/run-tests.sh -k inspect
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
VENV=${BPY_VENV:-$ROOT/blender/.venv}
PYTHON=${PYTHON311:-python3.11}
if ! "$VENV/bin/python" -c "import bpy, pytest" >/dev/null 2>&1; then
  echo "creating $VENV (pip bpy 4.5, pytest)" >&2
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/pip" install --quiet 'bpy>=4.5,<4.6' pytest
fi
if [ -z "${PATHSPACE_BIN:-}" ]; then
  (cd "$ROOT" && cargo build --release -p pathspace-cli)
  PATHSPACE_BIN=${CARGO_TARGET_DIR:-$ROOT/target}/release/pathspace
  export PATHSPACE_BIN
fi
cd "$ROOT"
exec "$VENV/bin/python" -m pytest blender/tests "$@"
