#!/usr/bin/env bash
# The ceiling of start selection per env type and skill: `wts ceiling` on the evaluation episodes of every
# cell, then OUT/ceiling.md (experiments/scripts/ceiling_table.py: a table per skill with the ceiling %,
# any-success %, random-start %, repeatability % and the top failure reasons).
#   SCALE=tiny|small|paper experiments/scripts/ceiling.sh [OUT=out/ceiling]
# Scale (SCALE, default small; episodes x starts x replays per cell):
#   tiny   2 x 3 x 2: a smoke test (CI)
#   small  20 x 16 x 5
#   paper  100 x 32 x 5
# Environment (overrides of the scale): SKILLS="grasp place" ENVS="1 2 3 4 5 6" SEED=1 EPISODES STARTS
#   REPLAYS WIDE=1 (the widened start sampler, wts ceiling --wide) NO_VALIDATE=1 (skip the oracle check of the
#   scenes, wts ceiling --no-validate) THREADS=0 WTS=build/default/experiments/wts
# Each cell is OUT/<skill>_env<E>_<tag>.jsonl, the tag naming the seed, scale and options (so runs of other
# settings sit side by side), with its stderr in <cell>.log and its summary line in <cell>.summary.json.
# Resumable: a finished cell is skipped; an interrupted one resumes from its .partial (wts ceiling).
# OUT/ceiling.md is rewritten from the cells of this run's settings every time.
set -euo pipefail
OUT=${1:-out/ceiling}
SCALE=${SCALE:-small}
case "$SCALE" in
  tiny) episodes=2 starts=3 replays=2 ;;
  small) episodes=20 starts=16 replays=5 ;;
  paper) episodes=100 starts=32 replays=5 ;;
  *) echo "ceiling.sh: SCALE=$SCALE: expected tiny, small or paper" >&2; exit 2 ;;
esac
EPISODES=${EPISODES:-$episodes}
STARTS=${STARTS:-$starts}
REPLAYS=${REPLAYS:-$replays}
SEED=${SEED:-1}
SKILLS=${SKILLS:-"grasp place"}
ENVS=${ENVS:-"1 2 3 4 5 6"}
THREADS=${THREADS:-0}
WTS=${WTS:-build/default/experiments/wts}
[[ -x "$WTS" ]] || { echo "ceiling.sh: WTS=$WTS: not an executable (build wts first)" >&2; exit 2; }
flags=()
tag="s${SEED}_k${EPISODES}_n${STARTS}_r${REPLAYS}"
if [[ "${WIDE:-0}" == 1 ]]; then flags+=(--wide); tag+="_wide"; fi
if [[ "${NO_VALIDATE:-0}" == 1 ]]; then flags+=(--no-validate); tag+="_novalidate"; fi
mkdir -p "$OUT"
cells=()
for skill in $SKILLS; do
  for env in $ENVS; do
    cell="$OUT/${skill}_env${env}_${tag}"
    cells+=("$cell.jsonl")
    [[ -f "$cell.jsonl" ]] && continue
    echo "ceiling.sh: $skill env $env ($EPISODES episodes x $STARTS starts x $REPLAYS replays)" >&2
    if ! "$WTS" ceiling --skill "$skill" --env "$env" --seed "$SEED" --episodes "$EPISODES" --starts "$STARTS" \
      --replays "$REPLAYS" --threads "$THREADS" "${flags[@]}" --out "$cell.jsonl" \
      < /dev/null > "$cell.summary.json.tmp" 2> "$cell.log"; then
      echo "ceiling.sh: wts ceiling failed for $skill env $env; $cell.log:" >&2
      tail -n 5 "$cell.log" >&2
      exit 1
    fi
    tail -n 1 "$cell.summary.json.tmp" > "$cell.summary.json.tmp2"
    mv "$cell.summary.json.tmp2" "$cell.summary.json"
    rm -f "$cell.summary.json.tmp"
  done
done
title="seed $SEED, $EPISODES episodes x $STARTS starts x $REPLAYS replays per cell"
[[ "${WIDE:-0}" == 1 ]] && title+=", wide sampler"
[[ "${NO_VALIDATE:-0}" == 1 ]] && title+=", scenes not validated"
/usr/bin/python3 "$(dirname "$0")/ceiling_table.py" "$OUT/ceiling.md" "$title" "${cells[@]}"
