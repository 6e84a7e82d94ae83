#!/usr/bin/env bash
# Ours vs Naive (paper, Table 2 rows "Naive" and "Ours"): for each skill, env type and seed, collect SCENES x
# CONFIGS rollouts with that seed, train graph (small preset) on them, and evaluate `--method ours` with the
# model and `--method naive` on the same evaluation episodes (evaluation seed = the seed; evaluation scenes never
# coincide with training ones); then OUT/table.md (success %, mean +- std over the seeds, the paper's layout:
# one row per method, a grasp and a place column per env type) and OUT/table.csv (one row per method, skill,
# env, with every seed's value).
#   experiments/scripts/ours_vs_naive.sh [SCENES=50] [CONFIGS=10] [EPOCHS=40] [EPISODES=50] [OUT=out/ours_vs_naive]
#     environment: SKILLS="grasp place" ENVS="1 2 3 4 5 6" SEEDS="1 2 3" WTS=build/default/experiments/wts
#                  DATA_DIR=folder of existing <skill>_env<N>_seed<S>.h5 / .wtsm to reuse (default OUT)
#                  PAPER_SCALE=1: 500 episodes and seeds 1..6 (the paper's); THREADS=0 (every core; one per process under a launcher); LR=1e-3;
#                  LAUNCHER="mpirun -n N" (or srun): collect, train and eval on N processes (docs/cluster.md);
#                  TRAIN_JOBS=K trainings side by side (default 1), each through TRAIN_LAUNCHER (default
#                  LAUNCHER; "" for plain processes, "srun -n 1 --exclusive" on a Slurm allocation);
#                  CLIP=0 (wts train --clip-grad-norm); KEYPOINTS=links (--keypoints); POS_SCALE=0 (--pos-scale,
#                  0 = wts train's default); SELECT=auc (wts train --select: auc | scene-auc); MESSAGES=1
#                  (wts train --position-messages, docs/network.md "Position messages"; 0 = the paper's plain
#                  GATv2)
#                  TRAIN_SEED=S: one dataset and model per skill and env type, collected and trained with seed S,
#                  evaluated on every seed of SEEDS (the spread is then over evaluation scenes only); default:
#                  each seed trains its own
# The datasets first, then the models, then the evaluations (each output depends only on its flags, so the
# order changes nothing). Resumable: a finished dataset, model or evaluation is never rebuilt (collect and eval resume their .partial,
# train --resume its state); re-run with the same arguments to continue after an interruption.
set -euo pipefail
SCENES=${1:-50}
CONFIGS=${2:-10}
EPOCHS=${3:-40}
EPISODES=${4:-50}
OUT=${5:-out/ours_vs_naive}
SKILLS=${SKILLS:-"grasp place"}
ENVS=${ENVS:-"1 2 3 4 5 6"}
SEEDS=${SEEDS:-"1 2 3"}
WTS=${WTS:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
read -ra train_launcher <<< "${TRAIN_LAUNCHER-${LAUNCHER:-}}"  # "" = a plain process
TRAIN_JOBS=${TRAIN_JOBS:-1}
THREADS=${THREADS:-0}
LR=${LR:-1e-3}  # Adam; the paper's 1e-4 is too slow for 40 epochs on 480 samples (affordance_table.sh)
CLIP=${CLIP:-0}  # Adam's gradient-norm clip (0 = off, as for docs/measurements.md's table; 1 for larger datasets)
KEYPOINTS=${KEYPOINTS:-links}
POS_SCALE=${POS_SCALE:-0}
SELECT=${SELECT:-auc}  # the best epoch by pooled (auc) or within-scene (scene-auc) validation AUC
MESSAGES=${MESSAGES:-1}  # position messages rank starts better than the plain GATv2 (docs/measurements.md "Ours vs Naive")
message_flag=()
if [[ "$MESSAGES" == 1 ]]; then message_flag=(--position-messages); elif [[ "$MESSAGES" != 0 ]]; then
  echo "ours_vs_naive.sh: MESSAGES=$MESSAGES: expected 0 or 1" >&2
  exit 2
fi
if [[ "${PAPER_SCALE:-0}" == 1 ]]; then
  EPISODES=500
  SEEDS="1 2 3 4 5 6"
fi
DATA_DIR=${DATA_DIR:-$OUT}
mkdir -p "$OUT" "$DATA_DIR"

# run NAME.summary.json CMD...: runs CMD (stdout's last line -> the summary), unless the summary exists.
run() {
  local summary=$1
  shift
  if [[ ! -s "$summary" ]]; then
    "$@" < /dev/null 2> "${summary%.summary.json}.log" | tail -n 1 > "$summary.tmp"
    mv "$summary.tmp" "$summary"
  fi
}

# cell SKILL ENV SEED: the names of one cell's files.
cell() {
  skill=$1 env=$2 seed=$3
  name="${skill}_env${env}_seed${seed}"
  train_seed=${TRAIN_SEED:-$seed}
  train_name=$name
  if [[ -n "${TRAIN_SEED:-}" ]]; then train_name="${skill}_env${env}_train${TRAIN_SEED}"; fi
  data="$DATA_DIR/$train_name.h5"
  model="$DATA_DIR/${train_name}_graph_small.wtsm"
}
cells() { for skill in $SKILLS; do for env in $ENVS; do for seed in $SEEDS; do echo "$skill $env $seed"; done; done; done; }

# 1. The datasets, one after the other (each on every process of the launcher).
while read -r c; do
  cell $c
  if [[ ! -f "$data" ]]; then
    "${launcher[@]}" "$WTS" collect --skill "$skill" --env "$env" --scenes "$SCENES" --configs-per-scene "$CONFIGS" \
      --seed "$train_seed" --threads "$THREADS" --out "$data" < /dev/null 2> "$OUT/$train_name.collect.log" | tail -n 1 > "$OUT/$train_name.collect.json"
  fi
done < <(cells)  # (every command reads /dev/null: a launcher forwards its stdin, which is this list)

# 2. The models: up to TRAIN_JOBS at once, each through TRAIN_LAUNCHER (a training uses at most the 3-4
# processes of a batch's scenes: side by side pays more, docs/cluster.md). A failed training stops the script.
# Trained: its summary is here, or a model without a training state (made elsewhere, e.g. in DATA_DIR).
# A model beside a state may be an interrupted run's best epoch so far: train --resume continues it.
train() {
  "${train_launcher[@]}" "$WTS" train --data "$data" --model graph --preset small --epochs "$EPOCHS" --batch 32 --seed "$train_seed" \
    --lr "$LR" --clip-grad-norm "$CLIP" --keypoints "$KEYPOINTS" --pos-scale "$POS_SCALE" --select "$SELECT" "${message_flag[@]}" --out "$model" --resume --threads "$THREADS" < /dev/null 2> "$OUT/$train_name.train.log" | tail -n 1 > "$OUT/$train_name.train.json.tmp"
  mv "$OUT/$train_name.train.json.tmp" "$OUT/$train_name.train.json"
}
declare -A queued
running=0
while read -r c; do
  cell $c
  if [[ -n "${queued[$train_name]:-}" ]]; then continue; fi
  queued[$train_name]=1
  if [[ ! -s "$OUT/$train_name.train.json" ]] && { [[ ! -f "$model" ]] || [[ -f "$model.state" ]]; }; then
    train &
    running=$((running + 1))
    if ((running >= TRAIN_JOBS)); then
      wait -n
      running=$((running - 1))
    fi
  fi
done < <(cells)
while ((running > 0)); do
  wait -n
  running=$((running - 1))
done

# 3. The evaluations, one after the other (each on every process of the launcher).
while read -r c; do
  cell $c
  run "$OUT/${name}_ours.summary.json" "${launcher[@]}" "$WTS" eval --method ours --model "$model" --skill "$skill" --env "$env" \
    --episodes "$EPISODES" --seed "$seed" --threads "$THREADS" --out "$OUT/${name}_ours.jsonl"
  run "$OUT/${name}_naive.summary.json" "${launcher[@]}" "$WTS" eval --method naive --skill "$skill" --env "$env" \
    --episodes "$EPISODES" --seed "$seed" --threads "$THREADS" --out "$OUT/${name}_naive.jsonl"
done < <(cells)

/usr/bin/python3 - "$OUT" "$SKILLS" "$ENVS" "$SEEDS" <<'PY'
import csv, json, pathlib, statistics, sys
out = pathlib.Path(sys.argv[1])
skills, envs, seeds = sys.argv[2].split(), [int(e) for e in sys.argv[3].split()], sys.argv[4].split()
methods = [("naive", "Naive"), ("ours", "Ours")]
rates, episodes = {}, {}  # (method, skill, env) -> [success % per seed]
for method, _ in methods:
    for skill in skills:
        for env in envs:
            for seed in seeds:
                p = out / f"{skill}_env{env}_seed{seed}_{method}.summary.json"
                if p.exists() and p.read_text().strip():
                    s = json.loads(p.read_text())
                    rates.setdefault((method, skill, env), []).append(100.0 * s["success_rate"])
                    episodes[(method, skill, env)] = s["episodes"]
def mean_std(v):
    return statistics.mean(v), (statistics.stdev(v) if len(v) > 1 else 0.0)
header = "| Method | " + " | ".join(f"Env {e} {skill}" for e in envs for skill in skills) + " |"
lines = [header, "|---" * (1 + len(envs) * len(skills)) + "|"]
for method, label in methods:
    cells = []
    for e in envs:
        for skill in skills:
            v = rates.get((method, skill, e))
            cells.append(f"{mean_std(v)[0]:.1f} ± {mean_std(v)[1]:.1f}" if v else "-")
    lines.append(f"| {label} | " + " | ".join(cells) + " |")
n_eps = sorted(set(episodes.values()))
lines += ["", f"Success %, mean ± std over seeds {' '.join(seeds)} (sample std; 0 for one seed); "
          f"{'/'.join(map(str, n_eps)) or '-'} evaluation episodes per seed and cell."]
text = "\n".join(lines) + "\n"
(out / "table.md").write_text(text)
with open(out / "table.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["method", "skill", "env", "seeds", "episodes", "mean_success_pct", "std_success_pct", "per_seed_pct"])
    for method, _ in methods:
        for skill in skills:
            for e in envs:
                v = rates.get((method, skill, e))
                if v:
                    m, s = mean_std(v)
                    w.writerow([method, skill, e, len(v), episodes[(method, skill, e)], f"{m:.2f}", f"{s:.2f}",
                                " ".join(f"{x:.2f}" for x in v)])
print(text, end="")
PY
