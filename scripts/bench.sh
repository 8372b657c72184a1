#!/usr/bin/env bash
# Benchmarks, each against its peer measured in the same run (see README.md):
#   scripts/bench.sh povray [ARGS]   pyre vs POV-Ray 3.7 on a 128³ RGB volume at 512×512,
#                                    equal error (<= 0.05 % mean vs a converged reference)
#   scripts/bench.sh simulate [ARGS] pyre's fire solver vs Blender's Mantaflow, same cells, cell
#                                    size and fps, no output; + with output, up-res, MGPCG sweep
#   scripts/bench.sh bake [ARGS]     bake throughput on a 256³ fog volume (1 and 2 threads,
#                                    in memory) and end-to-end bake vs plain read + write
#   scripts/bench.sh figures [ARGS]  the report's two figure set-ups to their last frames (454, 214):
#                                    wall time, sub-steps per frame, fastest hot and cold gas
#                                    (--before BINARY compares another build, --plot PNG)
#   scripts/bench.sh render [ARGS]   ray marcher: samples/s (rgb, spectral-16), 1->2 threads, the
#                                    procedural fire at 512x512 vs vdb_render, wall methods; the
#                                    sparse layout: its rate, memory against box and active voxels,
#                                    a 1024x2048x1024 sparse volume at 1920x1080 vs vdb_render
#   scripts/bench.sh nanovdb [ARGS]  NanoVDB's trilinear sampler against a dense array (the
#                                    measurement behind the sparse layout's own bricks)
#   scripts/bench.sh blender [ARGS]  the Blender add-on's pyre engine vs pyre render at 1920x1080
#                                    (render() <= 1.3x load + march), and Cycles at <= 2 % error
# Environment: BUILD_DIR (default build). Builds the benchmark first.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}

case "${1:-}" in
  povray)
    shift
    cmake --build "$build" --target bench_povray >/dev/null
    exec "$build/bench/bench_povray" --work "$build/bench-povray" "$@" ;;
  bake)
    shift
    cmake --build "$build" --target bench_bake >/dev/null
    exec "$build/bench/bench_bake" --work "$build/bench-bake" "$@" ;;
  simulate)
    shift
    cmake --build "$build" --target bench_simulate pyre >/dev/null
    exec /usr/bin/python3 "$root/bench/bench_simulate.py" --bench-binary "$build/bench/bench_simulate" \
      --pyre-binary "$build/standalone/pyre" "$@" ;;
  figures)
    shift
    cmake --build "$build" --target pyre >/dev/null
    exec /usr/bin/python3 "$root/bench/bench_figures.py" --pyre-binary "$build/standalone/pyre" \
      --work "$build/bench-figures" "$@" ;;
  nanovdb)
    shift
    cmake --build "$build" --target bench_nanovdb >/dev/null
    exec "$build/bench/bench_nanovdb" "$@" ;;
  render)
    shift
    cmake --build "$build" --target bench_render >/dev/null
    exec "$build/bench/bench_render" --work "$build/bench-render" "$@" ;;
  blender)
    shift
    cmake --build "$build" --target pyre pyre_plugin >/dev/null
    exec /usr/bin/python3 "$root/bench/bench_blender.py" --pyre-binary "$build/standalone/pyre" \
      --library "$build/plugin/libpyre.so" --work "$build/bench-blender" "$@" ;;
  *)
    echo "usage: scripts/bench.sh povray|bake|simulate|figures|render|nanovdb|blender [ARGS]" >&2; exit 2 ;;
esac
