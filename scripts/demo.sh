#!/usr/bin/env bash
# The README's main job on the embedded defaults. For now: bake the built-in procedural
# fire volume and look at the colour pipeline. Later stages (simulate, render) are
# added here, one step after another.
# Usage: scripts/demo.sh PYRE_BINARY OUT_DIR
#   OUT_DIR/fire_baked.vdb        procedural fire: temperature, density + emission (vec3s,
#                                 linear Rec.709, auto adaptation), 16 spectral band grids
#   OUT_DIR/blackbody_strip.png   black bodies 800-3000 K through the config's sRGB/Standard
#                                 view: top row unadapted, bottom adapted (auto white) to D65
#   OUT_DIR/blackbody_strip_1800K.png   the same, adapted from a fixed 1800 K
set -euo pipefail
pyre=$1; out=$2
mkdir -p "$out"
"$pyre" --version

# Bake: temperature (K) + density -> emission, with the sequence's auto adapting white.
"$pyre" bake builtin:fire -o "$out/fire_baked.vdb" --bands 16 \
  --preview-strip "$out/blackbody_strip.png"
# The strip again with a fixed adapting white, for comparison.
"$pyre" --quiet bake builtin:fire -o "$out/fire_baked_1800K.vdb" --adapt 1800 \
  --preview-strip "$out/blackbody_strip_1800K.png"
rm -f "$out/fire_baked_1800K.vdb"

echo "demo: outputs in $out:"
ls -l "$out"
