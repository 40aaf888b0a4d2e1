#!/usr/bin/env bash
# Builds the paper's dataset suite with `sgdb generate` and prints its stats
# table (subtasks per action, tasks per type, stages, instruction language),
# beside the shared real GRID scene when it is there.
#
#   examples/build_paper_suite.sh [OUT_DIR]        (default: data/paper-suite)
#
# Sets: objects30 .. objects70 (five GRID-style sets at 30/40/50/60/70 objects),
# unseen70 (70 objects, no scene or room layout of objects70),
# unseen70-vocab (the same, and no object label of objects70),
# long70 (long-horizon tasks: 2-4 goals, >= 3 rooms, >= 12 subtasks).
#
# Environment:
#   SGDB      the sgdb binary            (default: build/cli/sgdb)
#   SCENES    scenes per set             (default: 4)
#   TASKS     tasks per scene            (default: 500)
#   LH_TASKS  long-horizon tasks/scene   (default: 100)
#   SEED      base seed                  (default: 2024)
#   FULL=1    the paper's size: 40 scenes x 500 tasks = 20,000 tasks per set
#             (about 4 GB per 70-object set on disk)
#   CHECK=1   replay every set with `sgdb check-effects` (must be all matched)
#   GRID_MINI the real GRID scene to compare with
#             (default: ../shared/datasets/grid-mini when present)
set -euo pipefail

here="$(cd "$(dirname "$0")/.." && pwd)"
SGDB="${SGDB:-$here/build/cli/sgdb}"
OUT="${1:-$here/data/paper-suite}"
SCENES="${SCENES:-4}"
TASKS="${TASKS:-500}"
LH_TASKS="${LH_TASKS:-100}"
SEED="${SEED:-2024}"
if [[ "${FULL:-0}" == 1 ]]; then SCENES=40; TASKS=500; LH_TASKS=500; fi
GRID_MINI="${GRID_MINI:-$here/../shared/datasets/grid-mini}"

if [[ ! -x "$SGDB" ]]; then
  echo "build_paper_suite: no sgdb binary at $SGDB (build it, or set SGDB=...)" >&2
  exit 2
fi
mkdir -p "$OUT"

gen() {  # gen NAME ARGS...
  local name="$1"
  shift
  local t0 t1 ms
  t0=$(date +%s%N)
  "$SGDB" generate --out "$OUT/$name" --force "$@"
  t1=$(date +%s%N)
  ms=$(((t1 - t0) / 1000000))
  printf '%-16s %6d.%03d s\n' "$name" "$((ms / 1000))" "$((ms % 1000))" >> "$OUT/timings.txt"
}

: > "$OUT/timings.txt"
for n in 30 40 50 60 70; do
  gen "objects$n" --objects "$n" --scenes "$SCENES" --tasks-per-scene "$TASKS" \
    --seed "$((SEED + n))"
done
gen unseen70 --objects 70 --scenes "$SCENES" --tasks-per-scene "$TASKS" \
  --seed "$((SEED + 1070))" --first-scene 1000 --unseen-from "$OUT/objects70"
gen unseen70-vocab --objects 70 --scenes "$SCENES" --tasks-per-scene "$TASKS" \
  --seed "$((SEED + 2070))" --first-scene 2000 --unseen-from "$OUT/objects70" \
  --unseen-vocabulary
gen long70 --objects 70 --scenes "$SCENES" --tasks-per-scene "$LH_TASKS" \
  --seed "$((SEED + 3070))" --first-scene 3000 --long-horizon

sets=(objects30 objects40 objects50 objects60 objects70 unseen70 unseen70-vocab long70)
if [[ "${CHECK:-0}" == 1 ]]; then
  for s in "${sets[@]}"; do
    printf '%-16s ' "$s"
    "$SGDB" check-effects "$OUT/$s"
  done
fi

dirs=()
for s in "${sets[@]}"; do dirs+=("$OUT/$s"); done
[[ -d "$GRID_MINI" ]] && dirs+=("$GRID_MINI")
echo
echo "generation time per set:"
cat "$OUT/timings.txt"
echo
"$SGDB" dataset-stats "${dirs[@]}" --markdown
