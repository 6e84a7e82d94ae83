#!/usr/bin/env bash
# The shipped affordance models: for each skill, graph (small preset) trained on
# rollouts from all six env types, written to models/<skill>_small.wtsm (the default of `wts demo`).
#   experiments/scripts/ship_models.sh [SCENES=50] [CONFIGS=10] [EPOCHS=40] [SEED=1] [DATA=out/affordance]
#     environment: SKILLS="grasp place" LR=1e-3 CLIP=1 (Adam's gradient-norm clip; without it lr 1e-3 collapsed to
#                  a constant predictor on 2400 samples, docs/measurements.md) THREADS=0 WTS=build/default/experiments/wts
#                  LAUNCHER="mpirun -n N" (or srun): collect and train on N processes (docs/cluster.md)
#                  MODELS=models KEYPOINTS=links (wts train --keypoints) POS_SCALE=0 (--pos-scale; 0 = its default)
#                  MESSAGES=0 (1: wts train --position-messages; the shipped models are plain: with it the
#                  grasp model did worse, docs/measurements.md)
#                  MODEL=graph (the affordance model, models/<skill>_small.wtsm) or cvae (the Generative
#                  baseline, models/<skill>_cvae.wtsm: wts train --model cvae on the same datasets)
# Datasets are DATA/<skill>_env<N>.h5, named and collected exactly as experiments/scripts/affordance_table.sh
# does (an existing one is reused, so running that script first costs nothing here). Training splits by
# scene (0.2 validation) and keeps the best epoch by validation AUC. Resumable; a finished model is kept
# unless it is deleted.
set -euo pipefail
SCENES=${1:-50}
CONFIGS=${2:-10}
EPOCHS=${3:-40}
SEED=${4:-1}
DATA=${5:-out/affordance}
SKILLS=${SKILLS:-"grasp place"}
LR=${LR:-1e-3}
CLIP=${CLIP:-1}
KEYPOINTS=${KEYPOINTS:-links}
POS_SCALE=${POS_SCALE:-0}
MESSAGES=${MESSAGES:-0}
MODEL=${MODEL:-graph}
if [[ "$MODEL" != graph && "$MODEL" != cvae ]]; then
  echo "ship_models.sh: MODEL=$MODEL: expected graph or cvae" >&2
  exit 2
fi
message_flag=()
if [[ "$MESSAGES" == 1 ]]; then message_flag=(--position-messages); elif [[ "$MESSAGES" != 0 ]]; then
  echo "ship_models.sh: MESSAGES=$MESSAGES: expected 0 or 1" >&2
  exit 2
fi
THREADS=${THREADS:-0}
WTS=${WTS:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
MODELS=${MODELS:-models}
mkdir -p "$DATA" "$MODELS"
for skill in $SKILLS; do
  sets=()
  for env in 1 2 3 4 5 6; do
    data="$DATA/${skill}_env${env}.h5"
    if [[ ! -f "$data" ]]; then
      "${launcher[@]}" "$WTS" collect --skill "$skill" --env "$env" --scenes "$SCENES" --configs-per-scene "$CONFIGS" \
        --seed "$SEED" --out "$data" 2>/dev/null | tail -n 1 > "$DATA/${skill}_env${env}.collect.json"
    fi
    sets+=("$data")
  done
  if [[ "$MODEL" == cvae ]]; then
    out="$MODELS/${skill}_cvae.wtsm"
    work="$DATA/${skill}_all_cvae_small"
    if [[ ! -f "$work.summary.json" ]]; then
      rm -f "$work.wtsm"  # no training state for the CVAE: an interrupted training starts again
      "$WTS" train --data "$(IFS=,; echo "${sets[*]}")" --model cvae --preset small --epochs "$EPOCHS" \
        --batch 32 --seed "$SEED" --lr "$LR" --threads "$THREADS" --out "$work.wtsm" < /dev/null 2> "$work.log" \
        | tail -n 1 > "$work.summary.json.tmp"
      mv "$work.summary.json.tmp" "$work.summary.json"
    fi
  else
    out="$MODELS/${skill}_small.wtsm"
    work="$DATA/${skill}_all_graph_small"
    if [[ ! -f "$work.summary.json" ]]; then
      "${launcher[@]}" "$WTS" train --data "$(IFS=,; echo "${sets[*]}")" --model graph --preset small --epochs "$EPOCHS" \
        --batch 32 --seed "$SEED" --lr "$LR" --clip-grad-norm "$CLIP" --keypoints "$KEYPOINTS" --pos-scale "$POS_SCALE" "${message_flag[@]}" --threads "$THREADS" --out "$work.wtsm" --resume 2> "$work.log" \
        | tail -n 1 > "$work.summary.json.tmp"
      mv "$work.summary.json.tmp" "$work.summary.json"
    fi
  fi
  cp "$work.wtsm" "$out.tmp" && mv "$out.tmp" "$out"
  echo "$out: $(cat "$work.summary.json")"
done
