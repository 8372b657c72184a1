#!/usr/bin/env bash
# The README's main job: simulate -> bake -> render the embedded default scene.
# Usage: scripts/demo.sh PYRE_BINARY OUT_DIR
set -euo pipefail
pyre=$1; out=$2
mkdir -p "$out"
"$pyre" --version
