#!/usr/bin/env bash
# The two set-up commands of the README:
#   scripts/pyre.sh demo   install deps, build, run simulate -> bake -> render on the
#                          embedded default scene; images land in out/demo/
#   scripts/pyre.sh test   install deps, build, run the whole test suite (CTest, all but
#                          the benchmarks)
# Environment: BUILD_DIR (default build), JOBS (default: number of cores).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}
jobs=${JOBS:-$(nproc)}

"$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs"

case "${1:-}" in
  demo)
    exec "$root/scripts/demo.sh" "$build/standalone/pyre" "$root/out/demo" ;;
  test)
    cd "$build"
    # Tests run two at a time, each with two OpenMP threads: idle threads must sleep,
    # not spin, or they starve the other test of the two cores.
    export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
    # Everything but the benchmarks (label bench; scripts/bench.sh runs them).
    exec ctest --output-on-failure -j "$jobs" -LE bench ;;
  *)
    echo "usage: scripts/pyre.sh demo|test" >&2; exit 2 ;;
esac
