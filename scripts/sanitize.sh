#!/usr/bin/env bash
# The sanitizer build: clang-14 with AddressSanitizer and UndefinedBehaviorSanitizer
# (every UB report fatal) and the libFuzzer harnesses, pyre's own allocators replaced by
# plain malloc (PYRE_PLAIN_MALLOC). Runs the unit, CLI and external tests but those
# labelled `slow` (the simulator's minutes-long measurements, which run the same solver
# code as the short tests: 7-10 minutes each under the sanitizers) and `rss` (peak
# memory measurements: the sanitizers' shadow memory is not pyre's), and each fuzz
# harness for PYRE_FUZZ_SECONDS (30 s) on seeds made here.
# Environment: SANITIZE_BUILD_DIR (default build-sanitize), JOBS (default: cores),
# PYRE_FUZZ_SECONDS.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${SANITIZE_BUILD_DIR:-$root/build-sanitize}
jobs=${JOBS:-$(nproc)}

"$root/scripts/install-deps.sh" --sanitize
# -O1 with line tables: the sanitizers' usual build (at -O2 -g the template-heavy test
# files take minutes each to compile); no benchmarks.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DPYRE_BENCH=OFF \
  -DPYRE_SANITIZE=ON -DPYRE_FUZZ=ON -DPYRE_FUZZ_SECONDS="${PYRE_FUZZ_SECONDS:-30}" >/dev/null
cmake --build "$build" -j "$jobs"
cd "$build"
# Leak checking is off: OpenVDB, TBB and OCIO keep process-lifetime registries.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
exec ctest --output-on-failure -j "$jobs" -LE "slow|rss"
