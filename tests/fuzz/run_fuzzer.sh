#!/usr/bin/env bash
# run_fuzzer.sh BINARY NAME WORKDIR SECONDS DICT [REGRESSIONS_DIR]
# Writes the target's seeds into WORKDIR/seeds (SGDB_FUZZ_WRITE_SEEDS), then
# fuzzes for SECONDS with WORKDIR/corpus as the growing corpus.  A crash or a
# sanitizer report leaves its input in WORKDIR/artifacts/ and fails the test;
# copy it to tests/fuzz/regressions/NAME/ once fixed.
# FUZZ_RUNS=N: stop after N executions instead of SECONDS, inputs of at most
# FUZZ_MAX_LEN bytes (512) (the long runs of docs/bad-inputs.md).
set -euo pipefail
bin=$1 name=$2 work=$3 secs=$4 dict=${5:-} regress=${6:-}
rm -rf "$work/seeds"
mkdir -p "$work/seeds" "$work/corpus" "$work/artifacts"
SGDB_FUZZ_WRITE_SEEDS="$work/seeds" "$bin" >/dev/null
if [[ -n "${FUZZ_RUNS:-}" ]]; then
  args=(-runs="$FUZZ_RUNS" -max_len="${FUZZ_MAX_LEN:-512}")
else
  args=(-max_total_time="$secs")
fi
args+=(-timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/artifacts/")
[[ -n "$dict" ]] && args+=(-dict="$dict")
dirs=("$work/corpus" "$work/seeds")
[[ -n "$regress" && -d "$regress" ]] && dirs+=("$regress")
echo "fuzzing $name for ${secs}s: $bin ${args[*]} ${dirs[*]}"
# A small quarantine: the store targets allocate a lot per input, and page
# faults on fresh quarantine pages dominated their run time.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:quarantine_size_mb=16:malloc_context_size=10}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
exec "$bin" "${args[@]}" "${dirs[@]}"
