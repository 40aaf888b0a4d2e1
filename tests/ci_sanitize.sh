#!/usr/bin/env bash
# Sanitizer CI: the non-planner unit tests under AddressSanitizer +
# UndefinedBehaviorSanitizer (gcc), then every libFuzzer target for a short,
# bounded time (clang).  Any test failure, sanitizer report or fuzz crash
# fails the script.
#
#   tests/ci_sanitize.sh          both parts
#   tests/ci_sanitize.sh asan     only the ASan+UBSan unit tests  (build-asan, gcc)
#   tests/ci_sanitize.sh fuzz     only the fuzz targets           (build-fuzz, clang)
#   tests/ci_sanitize.sh ci       what CI runs (./setup.sh test): ONE clang build
#                                 with ASan+UBSan and libFuzzer instrumentation
#                                 (build-sanitize) that runs the unit tests under
#                                 the sanitizers and then each fuzz target for
#                                 FUZZ_SECONDS -- one build instead of two
#
# Environment:
#   JOBS                   parallel jobs (default: nproc)
#   ASAN_BUILD_DIR         default build-asan
#   FUZZ_BUILD_DIR         default build-fuzz
#   CI_BUILD_DIR           default build-sanitize
#   FUZZ_SECONDS           seconds per fuzz target (default 10)
#   SANITIZE_OPT           optimisation flags of both builds (default "-O1 -g1":
#                          half the compile time of -O2 -g, full stack traces)
#   SGDB_CRASH_ITERATIONS  kills in the crash test (default here: 30; the
#                          normal suite runs 100)
#   SGDB_GRID_MINI         the shared scene (default: ../shared/datasets/grid-mini)
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=${1:-all}
JOBS=${JOBS:-$(nproc)}
ASAN_DIR=${ASAN_BUILD_DIR:-build-asan}
FUZZ_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
FUZZ_SECONDS=${FUZZ_SECONDS:-10}
OPT=${SANITIZE_OPT:-"-O1 -g1"}
export SGDB_CRASH_ITERATIONS=${SGDB_CRASH_ITERATIONS:-30}
GRID_ARGS=()
[[ -n "${SGDB_GRID_MINI:-}" ]] && GRID_ARGS=(-DSGDB_GRID_MINI="$SGDB_GRID_MINI")

log() { printf '\033[1m==> %s\033[0m\n' "$*" >&2; }
START=$SECONDS

run_asan() {
  log "ASan+UBSan build ($ASAN_DIR)"
  cmake -S . -B "$ASAN_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSGDB_SANITIZE=ON \
    -DSGDB_WITH_PLANNER=OFF -DSGDB_BUILD_PYTHON=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$OPT -DNDEBUG" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="$OPT -DNDEBUG" "${GRID_ARGS[@]}" >/dev/null
  cmake --build "$ASAN_DIR" -j "$JOBS"
  log "unit tests under ASan+UBSan (crash test: $SGDB_CRASH_ITERATIONS kills)"
  # install: a nested build of examples/, not a unit test.
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
    ctest --test-dir "$ASAN_DIR" --output-on-failure -j "$JOBS" --timeout 900 -LE '^(fuzz|install)$'
}

# configure_clang_fuzz DIR: a clang build with libFuzzer + ASan + UBSan
# instrumentation (SGDB_FUZZ, cmake/SgdbFuzz.cmake), planner off.
configure_clang_fuzz() {
  CC=clang CXX=clang++ cmake -S . -B "$1" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSGDB_FUZZ=ON \
    -DSGDB_WITH_PLANNER=OFF -DSGDB_BUILD_PYTHON=OFF -DSGDB_FUZZ_SECONDS="$FUZZ_SECONDS" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$OPT -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="$OPT -DNDEBUG" \
    "${GRID_ARGS[@]}" >/dev/null
}

run_fuzz() {
  if ! command -v clang++ >/dev/null 2>&1; then
    log "clang++ not found: skipping the fuzz targets (apt-get install clang libclang-rt-14-dev)"
    return 0
  fi
  log "libFuzzer build ($FUZZ_DIR, clang)"
  configure_clang_fuzz "$FUZZ_DIR"
  cmake --build "$FUZZ_DIR" -j "$JOBS" --target sgdb_fuzzers
  log "fuzzing each target for ${FUZZ_SECONDS}s"
  ctest --test-dir "$FUZZ_DIR" --output-on-failure -j "$JOBS" -L '^fuzz$'
}

run_ci() {
  local dir=${CI_BUILD_DIR:-build-sanitize}
  if ! command -v clang++ >/dev/null 2>&1; then
    log "clang++ not found (setup.sh installs clang and libclang-rt-14-dev)"
    return 1
  fi
  log "clang ASan+UBSan+libFuzzer build ($dir)"
  configure_clang_fuzz "$dir"
  cmake --build "$dir" -j "$JOBS"
  log "unit tests under ASan+UBSan (crash test: $SGDB_CRASH_ITERATIONS kills), then each fuzz target ${FUZZ_SECONDS}s"
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
    ctest --test-dir "$dir" --output-on-failure -j "$JOBS" --timeout 900 -LE '^(fuzz|install)$'
  ctest --test-dir "$dir" --output-on-failure -j "$JOBS" -L '^fuzz$'
}

case "$MODE" in
  asan) run_asan ;;
  fuzz) run_fuzz ;;
  ci) run_ci ;;
  all) run_asan; run_fuzz ;;
  *) echo "usage: $0 [asan|fuzz|ci|all]" >&2; exit 64 ;;
esac
log "ci_sanitize $MODE passed in $((SECONDS - START)) s"
