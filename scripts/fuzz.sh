#!/usr/bin/env bash
# A long fuzzing run of one harness of the sanitizer build (scripts/sanitize.sh first):
#   scripts/fuzz.sh vdb_decoder|scene_parser|checkpoint|ocio_config [SECONDS [LIBFUZZER FLAGS...]]
# SECONDS defaults to 3600; flags such as -runs=1000000 (stop after that many
# executions) or -jobs=N pass through to libFuzzer.
# The corpus grows in build-sanitize/fuzz-work/NAME/corpus_NAME; findings land in
# .../findings_NAME/ (crash-*, timeout-*, oom-*) and end the run with a non-zero exit.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${SANITIZE_BUILD_DIR:-$root/build-sanitize}
name=${1:?usage: scripts/fuzz.sh vdb_decoder|scene_parser|checkpoint|ocio_config [SECONDS]}
harness=$build/tests/fuzz/fuzz_$name
[[ -x $harness ]] || { echo "fuzz.sh: $harness is not built: run scripts/sanitize.sh first" >&2; exit 2; }
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
exec "$root/tests/fuzz/run_fuzz.sh" "$harness" "$name" "${2:-3600}" "$build/tests/fuzz/fuzz_seeds" \
  "$build/standalone/pyre" "$root" "$build/fuzz-work/$name" "${@:3}"
