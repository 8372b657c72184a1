#!/usr/bin/env bash
# Runs one libFuzzer harness for a bounded time on a seed corpus made here, and prints
# libFuzzer's final statistics (executions, edge coverage). CTest's `fuzz` label runs each
# harness for 30 s this way; scripts/fuzz.sh runs them for as long as asked.
# Usage: run_fuzz.sh HARNESS NAME SECONDS FUZZ_SEEDS PYRE SOURCE_DIR [WORK_DIR [LIBFUZZER FLAGS...]]
set -euo pipefail
harness=$1 name=$2 seconds=$3 seeds=$4 pyre=$5 src=$6
work=${7:-$(mktemp -d)}
shift $(( $# < 7 ? $# : 7 ))
corpus=$work/corpus_$name
mkdir -p "$corpus" "$work/findings_$name"
case $name in
  vdb_decoder) "$seeds" "$corpus" ;;
  scene_parser) cp "$src"/scenes/*.toml "$corpus"/ ;;
  checkpoint)
    cat > "$work/tiny.toml" <<'TOML'
name = "tiny"
[domain]
cells = [8, 16, 8]
cell_size_m = 0.0625
scalar_upres = 2
[[source]]
shape = "disc"
centre_m = [0.25, 0.0625, 0.25]
radius_m = 0.1
[time]
duration_s = 0.2
fps = 20
[output]
emission_bands = 0
TOML
    "$pyre" -q simulate "$work/tiny.toml" -o "$work/sim" --frames 1 --checkpoint-every 1
    cp "$work/sim/.checkpoint/state.pyrecp" "$corpus/" ;;
  ocio_config) cp "$src"/ocio/config.ocio "$corpus"/ ;;
  *) echo "run_fuzz.sh: unknown harness $name" >&2; exit 2 ;;
esac
# Findings (crashes, sanitizer reports, timeouts) are written to findings_NAME/ and fail
# the run; inputs that are merely rejected are not findings.
cd "$work/findings_$name"
exec "$harness" "$corpus" -max_total_time="$seconds" -max_len=262144 -timeout=20 -rss_limit_mb=3072 \
  -print_final_stats=1 -artifact_prefix="$work/findings_$name/" "$@"
