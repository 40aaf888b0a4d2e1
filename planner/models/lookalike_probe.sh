#!/usr/bin/env bash
# Referring by room on the bundled campus scene, which has two white tables: node 2
# in the laboratory and node 23 in the office.  Eight instructions name one of them
# by its room; a plan is right when it picks the named object, puts it on the named
# table and finishes.  The robot starts near the corridor's bench (26), or near
# node $NEAR (NEAR=none: near nothing).  The last lines count the whole plans that
# are right, and, of the plans that put something on a white table, those that
# chose the table the room names (the referring by room alone).
#   [NEAR=N|none] planner/models/lookalike_probe.sh [SGDB_BINARY] [MODEL]
set -euo pipefail
cd "$(dirname "$0")/../.."
SGDB=${1:-build/cli/sgdb}
NEAR=${NEAR:-26}
ARGS=()  # plan's options: where the robot starts, which model
[[ "$NEAR" != none ]] && ARGS+=(--near "$NEAR")
[[ $# -ge 2 ]] && ARGS+=(--model "$2")
DB=$(mktemp -u "${TMPDIR:-/tmp}/sgdb-probe.XXXXXX.db")
trap 'rm -f "$DB" "$DB-wal" "$DB-shm"' EXIT
"$SGDB" add-scene --db "$DB" --name campus examples/data/campus/scene.1.scene_graph.json >/dev/null
right=0 placed=0 room_right=0
while IFS='|' read -r table object text; do
  out=$("$SGDB" plan --db "$DB" --scene campus "${ARGS[@]}" --json "$text" 2>/dev/null || true)
  verdict=wrong
  if grep -Eq "\"pick $object[ \"]" <<<"$out" && grep -q "\"place_to table $table\"" <<<"$out" &&
     grep -q '"finished": *true' <<<"$out"; then
    verdict=right
    right=$((right + 1))
  fi
  if grep -Eq '"place_to table (2|23)"' <<<"$out"; then
    placed=$((placed + 1))
    grep -q "\"place_to table $table\"" <<<"$out" && room_right=$((room_right + 1))
  fi
  plan=$(tr -d '\n' <<<"$out" | sed 's/.*"subtasks": *\[\([^]]*\)\].*/\1/')
  printf '%-5s table %-2s  %s\n       %s\n' "$verdict" "$table" "$text" "$plan"
done <<'LIST'
23|umbrella|Please bring the umbrella to the white table in the office
23|paper cup|Put the paper cup on the white table in the office
23|box 3|Take the yellow box from the laboratory to the table in the office
23|marker|Move the marker to the white table in the office
2|umbrella|Please bring the umbrella to the white table in the laboratory
2|paper cup|Put the paper cup on the table in the laboratory
2|stapler|Take the stapler to the white table in the laboratory
2|laptop|Bring the laptop to the table in the laboratory
LIST
echo "the named table: $room_right of $placed plans that put something on a white table"
echo "right: $right of 8"
