#!/usr/bin/env bash
# Remakes the shipped planner model, planner/models/grid-default.pt, and its
# evaluation report, planner/models/grid-default.eval.md.
#
#   planner/models/make-default.sh            # train + evaluate (about 35 min on 2 cores)
#   planner/models/make-default.sh --eval     # evaluate the committed model only
#   planner/models/make-default.sh --data     # make the data sets only
#   planner/models/make-default.sh --goal-reader  # train the goal reader only (seconds):
#                                             # planner/models/goal-reader.pt
#   planner/models/make-default.sh --ablation # the paper's ablation: the four variants trained
#                                             # for ABLATION_EPOCHS (6) epochs each on the same
#                                             # data, evaluated -> planner/models/ablation.md
#
# Data (all made by the project's own commands, seeds fixed below):
#   * generated training scenes: 8 scenes x 60 tasks at each of 30, 50 and 70
#     objects (sgdb generate, seeds 30, 50, 70, with $TRAIN_FLAGS below: start
#     states GRID never has, and large objects only their room tells apart),
#     and 8 workplace scenes x 60 tasks at 70 objects (seed 270, $WORK_FLAGS);
#     RECIPE=people adds people's wording ($TALK_FLAGS) to the first three, 8
#     ten-room houses x 60 tasks at 90 objects (seed 410, $HOUSE_FLAGS:
#     repeated room types, mostly no colours) and 4 scenes x 30 long-horizon
#     tasks (seed 430);
#   * the tasks of ../shared/datasets/grid-mini (the GRID authors' scene) minus a
#     held-out 20% (sgdb dataset-split, seed 2024), when that directory exists.
# Evaluation: the held-out grid-mini tasks, and generated scenes whose scene and
# room layouts do not occur in the training set (--unseen-from): at 40 and 70
# objects, with object labels never seen in training (--unseen-vocabulary), with
# look-alike large objects in other rooms (--look-alikes 0.3), long-horizon
# tasks of 12+ subtasks across 3+ rooms (--long-horizon), and workplace scenes
# with look-alikes (--workplace 1 --look-alikes 0.3), and ten-room houses without
# colours (gen-house).  The hand-written suite (tests/data/ood) is scored by
# --eval as well and is never trained on.
# The goal reader (planner/goal_reader.h, the goal read from the words for
# sgdb plan/eval --search) is a model of its own, trained on the 70-object and
# workplace sets above, the houses, 8 x 60 tasks in people's wording (seed
# 1001), 36 x 40 long-horizon tasks (seeds 430-434), 32 x 40 tasks whose
# container goals are said goal first (seeds 1002-1005: two sets of the
# container kinds alone) and 16 x 40 whose objects are named by what they stand
# near (seeds 1006-1007), 16 x 40 with go-to tasks, half of them to small
# objects (seeds 1008-1009), and, new with the state role and the averaged
# members: where the object lies said with one verb and a delivery then a go-to
# (seeds 1010-1013), containers left open (1014-1015), more go-to tasks to
# small objects (1016) and deliveries to a look-alike of the object's support
# (1017-1018), deliveries said as a list (1019-1020); its data does not change
# the network's.  Readers are compared on gen-read-near, gen-read-people,
# gen-read-from, gen-read-goto, gen-read-open, gen-read-alike and gen-read-list
# (seeds 2006, 2004, 2010, 2008, 2012, 2017, 2019; unseen layouts), never on
# the hand-written suite.  The reader averages 5
# classifiers trained from seeds 2 to 6 (--members 5).
# Training: planner/models/grid-default.json (seed 0, 1 torch thread: the same
# data and config give the same weights; two trainings side by side wrote
# byte-identical model tensors, while the checkpoint's optimizer section, which
# LibTorch keys by tensor address, differs in order and names, not in content).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SGDB="${SGDB:-$ROOT/build/cli/sgdb}"
GRID_MINI="${GRID_MINI:-$ROOT/../shared/datasets/grid-mini}"
WORK="${WORK:-$ROOT/build/model-data}"
MODELS="$ROOT/planner/models"
# RECIPE=default: the shipped model.  RECIPE=people: the candidate trained on
# people's wording and ten-room houses; RECIPE=houses: the shipped data plus
# the houses and long tasks (docs/ood-suite.md; neither is shipped).
RECIPE="${RECIPE:-default}"
case "$RECIPE" in
  default) MODEL="${MODEL:-$MODELS/grid-default.pt}" ;;  # where train writes and --eval reads
  people) MODEL="${MODEL:-$WORK/grid-people.pt}" ;;
  houses) MODEL="${MODEL:-$WORK/grid-houses.pt}" ;;  # the shipped data + houses + long tasks
  *) echo "make-default: RECIPE must be default, people or houses, not '$RECIPE'" >&2; exit 2 ;;
esac
MODE="${1:-train}"
[ -x "$SGDB" ] || { echo "make-default: $SGDB not built (./setup.sh build)" >&2; exit 2; }
mkdir -p "$WORK"

gen() {  # gen NAME OBJECTS SCENES TASKS SEED [extra...]
  local name=$1 objects=$2 scenes=$3 tasks=$4 seed=$5
  shift 5
  "$SGDB" generate --out "$WORK/$name" --objects "$objects" --scenes "$scenes" \
    --tasks-per-scene "$tasks" --seed "$seed" --force --quiet "$@"
}

# Training-set options (see docs/datasets.md): starts near a large object with
# an empty hand for the tasks GRID starts near nothing (--start-near) and for
# deliveries (--start-away), and look-alike large objects in other rooms.
# People's wording (docs/datasets.md): objects named by their label alone
# where that is unique, "from X" sources, go-to tasks, one-letter typos,
# relative clauses, terse instructions and qualifiers that are not needed.
# (*_CORE: without --extra-container, for sets that give their own.)
TALK_CORE=(--label-only 0.5 --from-source 0.25 --go-to 0.06 --typos 0.06 --relative-clauses 0.2
  --terse 0.08 --extra-room 0.1)
TALK_FLAGS=("${TALK_CORE[@]}" --extra-container 0.1)
if [ "$RECIPE" = people ]; then
  TRAIN_FLAGS=(${TRAIN_FLAGS:---start-near 0.5 --start-away 0.5 --look-alikes 0.2 ${TALK_FLAGS[@]}})
else
  TRAIN_FLAGS=(${TRAIN_FLAGS:---start-near 0.5 --start-away 0.5 --look-alikes 0.2})
fi
TRAIN=()
for n in 30 50 70; do
  gen "gen-train-$n" "$n" 8 60 "$n" "${TRAIN_FLAGS[@]}"
  TRAIN+=("$WORK/gen-train-$n")
done
# Workplace scenes (laboratory, office, meeting room ...: the paper's campus demo)
# with more look-alikes, in addition to the home ones.
WORK_FLAGS=(${WORK_FLAGS:---start-near 0.5 --start-away 0.5 --look-alikes 0.3 --workplace 1})
gen gen-train-work-70 70 8 60 270 "${WORK_FLAGS[@]}"
TRAIN+=("$WORK/gen-train-work-70")
# Houses as people annotate them: 10 rooms with repeated types (two
# bathrooms), most scenes without colours, label-only references.
HOUSE_CORE=(--rooms 10 --no-colors 0.7 --repeat-rooms 0.4 --start-near 0.5 --start-away 0.5
  --look-alikes 0.2 --label-only 0.8 --from-source 0.3 --go-to 0.08 --typos 0.06
  --relative-clauses 0.25 --terse 0.1 --extra-room 0.15)
HOUSE_FLAGS=("${HOUSE_CORE[@]}" --extra-container 0.15)
# (gen-train-house-90 is also the --unseen-from reference of the gen-house test set.)
gen gen-train-house-90 90 8 60 410 "${HOUSE_FLAGS[@]}"
# Long tasks (2-4 goals across 3+ rooms), a third of the scenes without colours.
gen gen-train-long-70 70 4 30 430 --long-horizon --no-colors 0.3 --label-only 0.5 --typos 0.06 \
  --relative-clauses 0.2
if [ "$RECIPE" != default ]; then
  TRAIN+=("$WORK/gen-train-house-90" "$WORK/gen-train-long-70")
fi
# The goal reader's own sets: people's wording, and more long tasks (with and
# without colours, ten-room houses, workplaces).
gen gen-train-talk-70 70 8 60 1001 --start-near 0.5 --start-away 0.5 --look-alikes 0.2 "${TALK_FLAGS[@]}"
gen gen-train-long-b 70 8 40 431 --long-horizon --no-colors 0.3 --label-only 0.5 --typos 0.06 \
  --relative-clauses 0.2 --from-source 0.25 --extra-room 0.1 --extra-container 0.1
gen gen-train-long-c 90 8 40 432 --rooms 10 --long-horizon --no-colors 0.7 --repeat-rooms 0.4 \
  --label-only 0.8
gen gen-train-long-d 70 8 40 433 --long-horizon --start-near 0.5 --start-away 0.5 --look-alikes 0.2
gen gen-train-long-e 50 8 40 434 --long-horizon --workplace 0.5 --label-only 0.3 --from-source 0.2
# People say a container task goal first, the closing after ("put the mug in
# the drawer and close it"; --people-frames): homes and ten-room houses.
gen gen-train-people-70 70 8 40 1002 --start-near 0.5 --start-away 0.5 --look-alikes 0.2 \
  "${TALK_FLAGS[@]}" --people-frames 0.6
gen gen-train-people-house-90 90 8 40 1003 "${HOUSE_FLAGS[@]}" --people-frames 0.6
# The container kinds alone, said goal first: "take the whisk out of the
# drawer, shut it, and put it on the counter" is otherwise a handful of tasks.
BOX_KINDS=move_RevOpen_pick_RevClose_move_place_to_finish,move_LongOpen_pick_LongClose_move_place_to_finish
BOX_KINDS+=,move_RevOpen_pick_RevClose_finish,move_LongOpen_pick_LongClose_finish
BOX_KINDS+=,move_RevOpen_place_to_RevClose_finish,move_LongOpen_place_to_LongClose_finish
BOX_KINDS+=,move_RevOpen_place_to_RevClose_move_finish,move_LongOpen_place_to_LongClose_move_finish
gen gen-train-people-box-90 90 8 40 1004 "${HOUSE_FLAGS[@]}" --people-frames 0.8 --task-types "$BOX_KINDS"
gen gen-train-people-box-70 70 8 40 1005 --start-near 0.5 --start-away 0.5 --look-alikes 0.2 \
  "${TALK_FLAGS[@]}" --people-frames 0.8 --task-types "$BOX_KINDS"
# Things named by what they stand near ("the lamp by the desk"; --nearness),
# where the named neighbour is no goal of the task, some with a size word that
# tells nothing apart ("the lamp by the small desk"; --size-words).
NEAR_FLAGS=(--nearness 0.7 --extra-container 0.4 --size-words 0.3)
gen gen-train-near-70 70 8 40 1006 --start-near 0.5 --start-away 0.5 --look-alikes 0.2 \
  "${TALK_CORE[@]}" "${NEAR_FLAGS[@]}"
gen gen-train-near-house-90 90 8 40 1007 "${HOUSE_CORE[@]}" "${NEAR_FLAGS[@]}"
# Go-to tasks, a share of them to small objects ("walk over to the candlestick
# on the mantelpiece"; --go-to-small).
GOTO_FLAGS=(--label-only 0.8 --go-to 0.2 --go-to-small 0.5 --relative-clauses 0.25 --extra-room 0.15
  --extra-container 0.3 --nearness 0.3 --typos 0.06)
gen gen-train-goto-70 70 8 40 1008 --start-near 0.5 --look-alikes 0.2 "${GOTO_FLAGS[@]}"
gen gen-train-goto-house-90 90 8 40 1009 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  "${GOTO_FLAGS[@]}"
# Where the object lies said with one verb ("carry the can from the potting
# table over to the plant shelf"; --people-from), and a delivery then a go-to
# ("put the book on the bench, then go to the couch"; --then-go-to).
FROM_KINDS=pick_move_place_to_finish,move_pick_place_to_finish,pick_place_to_finish,move_pick_finish
FROM_FLAGS=(--label-only 0.7 --from-source 0.8 --people-from 0.7 --typos 0.06
  --relative-clauses 0.2 --extra-container 0.2 --nearness 0.3 --size-words 0.2
  --task-types "$FROM_KINDS")
gen gen-train-from-70 70 8 40 1010 --start-near 0.5 --start-away 0.5 --look-alikes 0.2 \
  "${FROM_FLAGS[@]}"
gen gen-train-from-house-90 90 8 40 1011 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  --start-near 0.5 --start-away 0.5 "${FROM_FLAGS[@]}"
THEN_KINDS=move_pick_place_to_move_finish,pick_move_place_to_move_finish
THEN_FLAGS=(--label-only 0.7 --then-go-to 0.7 --typos 0.06 --relative-clauses 0.2
  --extra-container 0.2 --nearness 0.3 --task-types "$THEN_KINDS")
gen gen-train-then-70 70 8 30 1012 --look-alikes 0.2 "${THEN_FLAGS[@]}"
gen gen-train-then-house-90 90 8 30 1013 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  "${THEN_FLAGS[@]}"
# Containers opened and left open ("open the wardrobe and leave it open";
# --leave-open), beside container tasks said goal first, which close them again.
OPEN_FLAGS=(--label-only 0.7 --leave-open 0.5 --people-frames 0.5 --typos 0.06
  --relative-clauses 0.2 --extra-container 0.2 --start-near 0.5)
gen gen-train-open-70 70 8 40 1014 --look-alikes 0.2 "${OPEN_FLAGS[@]}"
gen gen-train-open-house-90 90 8 40 1015 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  "${OPEN_FLAGS[@]}"
# More go-to tasks to small objects: "go to the jar" is not "get the jar".
gen gen-train-goto-small-80 80 8 30 1016 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 \
  --start-near 0.5 --label-only 0.8 --go-to 0.5 --go-to-small 0.7 --relative-clauses 0.25 \
  --extra-room 0.15 --extra-container 0.3 --nearness 0.3 --typos 0.06
# The label of what the object stands by said again as the destination ("put
# the lamp by the table in the study on the table in the hall";
# --same-label-target), among look-alikes.
ALIKE_KINDS=pick_move_place_to_finish,move_pick_place_to_finish,pick_place_to_finish
ALIKE_KINDS+=,pick_move_place_to_move_finish
ALIKE_FLAGS=(--look-alikes 0.4 --same-label-target 0.8 --nearness 0.6 --extra-container 0.5
  --label-only 0.7 --people-frames 0.5 --from-source 0.3 --people-from 0.5 --relative-clauses 0.2
  --typos 0.06 --start-near 0.5 --start-away 0.5 --size-words 0.4 --task-types "$ALIKE_KINDS")
gen gen-train-alike-70 70 8 40 1017 "${ALIKE_FLAGS[@]}"
gen gen-train-alike-house-90 90 8 40 1018 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  "${ALIKE_FLAGS[@]}"
# Two or three deliveries said as a list ("put the mug on the shelf, the plate
# on the table"; "the lamp goes on the desk, and the vase on the shelf";
# --listed), in few rooms.
LIST_FLAGS=(--long-horizon --min-goals 2 --max-goals 3 --min-rooms 1 --min-subtasks 6
  --listed 0.8 --label-only 0.7 --look-alikes 0.3 --nearness 0.8 --size-words 0.3
  --extra-container 0.2 --relative-clauses 0.2 --typos 0.06)
gen gen-train-list-70 70 8 40 1019 "${LIST_FLAGS[@]}"
gen gen-train-list-house-90 90 8 40 1020 --rooms 10 --no-colors 0.7 --repeat-rooms 0.4 \
  "${LIST_FLAGS[@]}"
# Held-out sets to compare goal readers on (sgdb eval --read-goals): unseen
# layouts, the wordings above.
gen gen-read-near 80 4 50 2006 "${HOUSE_CORE[@]}" --nearness 0.6 --extra-container 0.6 \
  --unseen-from "$WORK/gen-train-near-house-90"
gen gen-read-people 80 4 50 2004 "${HOUSE_FLAGS[@]}" --people-frames 0.7 \
  --unseen-from "$WORK/gen-train-people-house-90"
gen gen-read-from 80 4 50 2010 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 --label-only 0.7 \
  --from-source 0.6 --people-from 0.6 --then-go-to 0.6 --typos 0.06 --relative-clauses 0.2 \
  --extra-container 0.2 --nearness 0.3 --unseen-from "$WORK/gen-train-from-house-90"
gen gen-read-goto 80 4 50 2008 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 --start-near 0.5 \
  --label-only 0.8 --go-to 0.4 --go-to-small 0.5 --relative-clauses 0.25 --extra-room 0.15 \
  --extra-container 0.3 --nearness 0.3 --typos 0.06 --unseen-from "$WORK/gen-train-goto-house-90"
gen gen-read-open 80 4 50 2012 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 "${OPEN_FLAGS[@]}" \
  --unseen-from "$WORK/gen-train-open-house-90"
gen gen-read-alike 80 4 50 2017 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 "${ALIKE_FLAGS[@]}" \
  --unseen-from "$WORK/gen-train-alike-house-90"
gen gen-read-list 80 4 50 2019 --rooms 10 --no-colors 0.5 --repeat-rooms 0.4 "${LIST_FLAGS[@]}" \
  --unseen-from "$WORK/gen-train-list-house-90"
READER_DATA=""
for d in gen-train-70 gen-train-work-70 gen-train-house-90 gen-train-long-70 gen-train-talk-70 \
  gen-train-long-b gen-train-long-c gen-train-long-d gen-train-long-e gen-train-people-70 \
  gen-train-people-house-90 gen-train-people-box-90 gen-train-people-box-70 gen-train-near-70 \
  gen-train-near-house-90 gen-train-goto-70 gen-train-goto-house-90 gen-train-from-70 \
  gen-train-from-house-90 gen-train-then-70 gen-train-then-house-90 gen-train-open-70 \
  gen-train-open-house-90 gen-train-goto-small-80 gen-train-alike-70 gen-train-alike-house-90 \
  gen-train-list-70 gen-train-list-house-90; do
  READER_DATA="${READER_DATA:+$READER_DATA,}$WORK/$d"
done
TEST=()
if [ -d "$GRID_MINI" ]; then
  "$SGDB" dataset-split "$GRID_MINI" --out-a "$WORK/gm-train" --out-b "$WORK/gm-test" \
    --fraction-b 0.2 --seed 2024 --force
  TRAIN=("$WORK/gm-train" "${TRAIN[@]}")
  TEST+=("$WORK/gm-test")
else
  echo "make-default: $GRID_MINI not found; training on generated scenes only" >&2
fi
test_set() {  # test_set NAME OBJECTS SCENES TASKS SEED [extra...]: gen, then evaluate on it
  gen "$@"
  TEST+=("$WORK/$1")
}
test_set gen-unseen-40 40 4 50 140 --unseen-from "$WORK/gen-train-70"
test_set gen-unseen-70 70 4 50 170 --unseen-from "$WORK/gen-train-70"
test_set gen-unseen-vocab 50 4 50 77 --unseen-vocabulary
test_set gen-look-alikes 70 4 50 190 --look-alikes 0.3 --unseen-from "$WORK/gen-train-70"
test_set gen-long 70 2 40 303 --long-horizon --unseen-from "$WORK/gen-train-70"
test_set gen-workplace 50 4 50 210 --workplace 1 --look-alikes 0.3 \
  --unseen-from "$WORK/gen-train-work-70"
test_set gen-house 90 2 50 510 --rooms 10 --no-colors 1 --repeat-rooms 0.4 --label-only 1 \
  --from-source 0.3 --go-to 0.1 --relative-clauses 0.25 --terse 0.1 \
  --unseen-from "$WORK/gen-train-house-90"
DATA="$(IFS=,; echo "${TRAIN[*]}")"
[ "$MODE" = "--data" ] && { echo "make-default: data sets in $WORK"; exit 0; }

train() {  # train OUT [extra...]
  local out=$1
  shift
  "$SGDB" train --data "$DATA" --config "$MODELS/grid-default.json" --out "$out" --quiet "$@"
}

if [ "$MODE" = "train" ]; then
  train "$MODEL" --json > "$WORK/grid-default.train.json"
fi
if [ "$MODE" = "train" ] || [ "$MODE" = "--goal-reader" ]; then
  "$SGDB" train --goal-reader --data "$READER_DATA" --out "$MODELS/goal-reader.pt" --seed 2 \
    --members 5
  [ "$MODE" = "--goal-reader" ] && exit 0
fi

report() {  # report MODEL TITLE
  local model=$1 title=$2
  echo "### $title"
  echo
  echo "| data set | samples | tasks | action | object | subtask | task |"
  echo "|---|---:|---:|---:|---:|---:|---:|"
  for t in "${TEST[@]}"; do
    "$SGDB" eval --model "$model" "$t" --threads 1 --markdown-row "$(basename "$t")"
  done
  echo
}

if [ "$MODE" = "--ablation" ]; then
  EPOCHS="${ABLATION_EPOCHS:-6}"
  {
    echo "# Ablation (made by planner/models/make-default.sh --ablation)"
    echo
    echo "Each variant: planner/models/grid-default.json with --variant V and --epochs $EPOCHS,"
    echo "the same training data and seed as the shipped model."
    echo
  } > "$MODELS/ablation.md"
  for v in full no-gat no-enhancer no-gat-no-enhancer; do
    train "$WORK/grid-$v.pt" --variant "$v" --epochs "$EPOCHS" > /dev/null
    report "$WORK/grid-$v.pt" "variant $v" >> "$MODELS/ablation.md"
  done
  cat "$MODELS/ablation.md"
  exit 0
fi

{
  echo "# Shipped model: evaluation (made by planner/models/make-default.sh)"
  echo
  report "$MODEL" "$(basename "$MODEL") (variant full), teacher-forced"
  echo "### closed loop (each task from stage 0 until finish; success = the goal state is reached)"
  echo
  echo "| data set | tasks | success | finished | masked steps |"
  echo "|---|---:|---:|---:|---:|"
  for t in "${TEST[@]}"; do
    "$SGDB" eval --closed-loop --quiet --model "$MODEL" "$t" \
      --markdown-row "$(basename "$t")"
  done
  echo
  echo "### closed loop by search toward the goal read from the words (sgdb eval --closed-loop --search)"
  echo
  echo "| data set | tasks | success | finished | masked steps |"
  echo "|---|---:|---:|---:|---:|"
  for t in "${TEST[@]}"; do
    "$SGDB" eval --closed-loop --search --quiet --model "$MODEL" "$t" \
      --markdown-row "$(basename "$t")"
  done
  echo
  echo "### the hand-written suite (tests/data/ood: never trained on; docs/ood-suite.md)"
  echo
  echo '```'
  SGDB_GRID_MINI="$GRID_MINI" "$SGDB" eval --suite "$ROOT"/tests/data/ood/*.tasks.json \
    --model "$MODEL" 2> /dev/null
  echo '```'
} > "${MODEL%.pt}.eval.md"
cat "${MODEL%.pt}.eval.md"
