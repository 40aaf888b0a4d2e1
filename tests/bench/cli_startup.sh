#!/usr/bin/env bash
# Wall time of the sgdb commands that do not plan (the program loads its
# LibTorch module only for planner commands, cli/planner_module.h):
#   tests/bench/cli_startup.sh [SGDB] [OTHER_SGDB]
# prints the median over RUNS (default 20) runs of each command, in ms, for
# SGDB (default build/cli/sgdb) and, when given, OTHER_SGDB side by side.
set -euo pipefail
cd "$(dirname "$0")/../.."
A=${1:-build/cli/sgdb}
B=${2:-}
RUNS=${RUNS:-20}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$A" add-scene --db "$tmp/w.db" --name home examples/data/home/scene.1.scene_graph.json >/dev/null
median_ms() {  # command...
  local t=()
  for ((i = 0; i < RUNS; i++)); do
    local s e
    s=$(date +%s%N)
    "$@" >/dev/null 2>&1 || true
    e=$(date +%s%N)
    t+=($(((e - s) / 1000)))
  done
  printf '%s\n' "${t[@]}" | sort -n | awk '{a[NR]=$1} END {printf "%.1f", a[int((NR+1)/2)]/1000}'
}
printf '%-34s %10s%s\n' "command" "ms" "${B:+   other ms}"
for cmd in "--help" "--version" "help sql" "sql --db $tmp/w.db SELECT 1" \
           "sql --db $tmp/w.db SELECT count(*) FROM sqlite_master"; do
  # shellcheck disable=SC2086
  a=$(median_ms "$A" $cmd)
  if [[ -n "$B" ]]; then
    # shellcheck disable=SC2086
    b=$(median_ms "$B" $cmd)
    printf '%-34s %10s %10s\n' "sgdb ${cmd/$tmp\//}" "$a" "$b"
  else
    printf '%-34s %10s\n' "sgdb ${cmd/$tmp\//}" "$a"
  fi
done
