#!/usr/bin/env bash
# Writes the POV-Ray validation volumes (see README.md beside this file) into DIR
# (default out/validation) and, with --check, validates each against POV-Ray at its
# documented tolerance. PYRE: the pyre command (default build/standalone/pyre).
#   scenes/validation/generate.sh [DIR] [--check]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
pyre=${PYRE:-$root/build/standalone/pyre}
dir=$root/out/validation
check=0
for a in "$@"; do
  case "$a" in
    --check) check=1 ;;
    *) dir=$a ;;
  esac
done
mkdir -p "$dir"

"$pyre" validate scene smooth-fire --size 48 -o "$dir/smooth-fire.vdb"
"$pyre" validate scene turbulent-fire --size 48 -o "$dir/turbulent-fire.vdb"
"$pyre" validate scene voxel-noise --size 48 -o "$dir/voxel-noise.vdb"
# A frame of the default simulation (1 s in): the embedded scene, 24 frames.
if [ ! -f "$dir/sim/fire.0024.vdb" ]; then
  "$pyre" simulate -o "$dir/sim" --frames 24
fi

if [ "$check" = 1 ]; then
  # tolerances: % mean relative error at pyre's step of 1/2 voxel (README.md)
  "$pyre" validate povray "$dir/smooth-fire.vdb" -o "$dir/check-smooth-fire" --tolerance 0.1
  "$pyre" validate povray "$dir/smooth-fire.vdb" -o "$dir/check-smooth-fire-oblique" --tolerance 0.1 \
      --eye 1.1,1.25,1.6 --look-at 0,0.48,0 --up 0.1,1,0.05 --width 384 --height 256
  "$pyre" validate povray "$dir/turbulent-fire.vdb" -o "$dir/check-turbulent-fire" --tolerance 0.1
  "$pyre" validate povray "$dir/voxel-noise.vdb" -o "$dir/check-voxel-noise" --tolerance 0.2
  "$pyre" validate povray "$dir/sim/fire.0024.vdb" -o "$dir/check-sim-frame" --tolerance 0.2
fi
