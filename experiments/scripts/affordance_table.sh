#!/usr/bin/env bash
# Validation accuracy and ROC AUC of the affordance models trained per env type (docs/measurements.md "Affordance models per env type"): for each
# skill and env type, collect SCENES x CONFIGS rollouts (paper: 50 x 10), train graph (small; and paper with
# PAPER=1) and the three ablations on the same data, and write OUT/table.md with the majority-class accuracy
# beside them.
#   experiments/scripts/affordance_table.sh [SCENES=50] [CONFIGS=10] [EPOCHS=40] [SEED=1] [OUT=out/affordance]
#     environment: SKILLS="grasp place" ENVS="1 2 3 4 5 6" PAPER=0|1 LR=1e-3 THREADS=0
#                  LAUNCHER="mpirun -n N" (or srun): collect and train on N processes (docs/cluster.md)
#                  WTS=build/default/experiments/wts
# LR: Adam's learning rate. The paper's 1e-4 learns too slowly on 480 training samples in 40 epochs (graph
# small, grasp env 2: validation AUC 0.775 at epoch 42 against 0.834 at epoch 38 with 1e-3; docs/measurements.md).
# Resumable: finished datasets and models are kept; re-running continues (collect resumes its .partial).
set -euo pipefail
SCENES=${1:-50}
CONFIGS=${2:-10}
EPOCHS=${3:-40}
SEED=${4:-1}
OUT=${5:-out/affordance}
SKILLS=${SKILLS:-"grasp place"}
ENVS=${ENVS:-"1 2 3 4 5 6"}
WTS=${WTS:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
LR=${LR:-1e-3}
THREADS=${THREADS:-0}
MODELS="graph:small graph-eef:small pointnet-joint:small pointnet-cartesian:small"
if [[ "${PAPER:-0}" == 1 ]]; then MODELS="$MODELS graph:paper"; fi
mkdir -p "$OUT"
for skill in $SKILLS; do
  for env in $ENVS; do
    data="$OUT/${skill}_env${env}.h5"
    if [[ ! -f "$data" ]]; then
      "${launcher[@]}" "$WTS" collect --skill "$skill" --env "$env" --scenes "$SCENES" --configs-per-scene "$CONFIGS" \
        --seed "$SEED" --out "$data" 2>/dev/null | tail -n 1 > "$OUT/${skill}_env${env}.collect.json"
    fi
    for spec in $MODELS; do
      model=${spec%%:*}
      preset=${spec##*:}
      name="$OUT/${skill}_env${env}_${model}_${preset}"
      if [[ ! -f "$name.summary.json" ]]; then
        "${launcher[@]}" "$WTS" train --data "$data" --model "$model" --preset "$preset" --epochs "$EPOCHS" --batch 32 \
          --seed "$SEED" --lr "$LR" --threads "$THREADS" --out "$name.wtsm" --resume 2> "$name.log" | tail -n 1 > "$name.summary.json.tmp"
        mv "$name.summary.json.tmp" "$name.summary.json"
      fi
    done
  done
done
/usr/bin/python3 - "$OUT" "$MODELS" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
models = sys.argv[2].split()
lines = ["| skill | env | samples (positive) | majority acc | " + " | ".join(f"{m} acc / AUC (s to best)" for m in models) + " |",
         "|---" * (4 + len(models)) + "|"]
for c in sorted(out.glob("*.collect.json")):
    skill, env = c.stem.replace(".collect", "").split("_env")
    col = json.loads(c.read_text())
    cells, majority = [], "-"
    for m in models:
        model, preset = m.split(":")
        p = out / f"{skill}_env{env}_{model}_{preset}.summary.json"
        if not p.exists() or not p.read_text().strip():
            cells.append("-"); continue
        s = json.loads(p.read_text())
        f = lambda x: "-" if x is None else f"{x:.3f}"
        majority = f(s.get("majority_accuracy"))
        cells.append(f'{f(s.get("val_accuracy"))} / {f(s.get("val_auc"))} ({s.get("time_to_best", 0):.0f} s)')
    lines.append(f'| {skill} | {env} | {col.get("samples")} ({col.get("positives")}) | {majority} | ' + " | ".join(cells) + " |")
(out / "table.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
PY
