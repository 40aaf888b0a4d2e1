#!/usr/bin/env bash
# The main job: the closed planning loop on the bundled home and campus scenes
# (the GRID paper's simulation and real-robot demos), then the recorded
# history read back from the store.
#   examples/demo.sh [SGDB_BINARY] [DB]
set -euo pipefail
cd "$(dirname "$0")/.."
SGDB=${1:-build/cli/sgdb}
DB=${2:-data/demo.db}
mkdir -p "$(dirname "$DB")"
rm -f "$DB" "$DB-wal" "$DB-shm"

"$SGDB" add-scene --db "$DB" --name home examples/data/home/scene.1.scene_graph.json
"$SGDB" add-scene --db "$DB" --name campus examples/data/campus/scene.1.scene_graph.json

echo
echo "== home: the paper's simulation demo"
# The robot starts in the living room, near the sofa (node 20).
"$SGDB" plan --db "$DB" --scene home --near 20 \
  "Please help me take the teacup from the dining table to the kitchen table" || true

echo
echo "== campus: the paper's real-robot demo"
# The robot starts in the corridor, near the bench (node 26).
"$SGDB" plan --db "$DB" --scene campus --near 26 \
  "Please bring the yellow box on the table in the laboratory to the table in the meeting room" || true

echo
echo "== the recorded history"
if "$SGDB" sql --help >/dev/null 2>&1; then
  "$SGDB" sql --db "$DB" "SELECT episode_id, stage, cause, subtask FROM stage ORDER BY episode_id, stage"
else
  "$SGDB" info --db "$DB"
fi
