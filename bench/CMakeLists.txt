# Benchmarks: built with the project, run by scripts/bench.sh (see README.md).
