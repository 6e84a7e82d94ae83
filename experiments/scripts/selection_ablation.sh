#!/usr/bin/env bash
# How Ours chooses its start (docs/measurements.md "Ours vs Naive"): with the per-env models of
# experiments/scripts/ours_vs_naive.sh, evaluate these variants of `wts eval --method ours` on the same
# evaluation episodes (same --seed and --episodes: the same scenes and the same drawn viewing starts):
#   paper       3 drawn starts, Ipopt from each, unbounded, no fallback (the paper's Appendix B.3)
#   unbounded   the best 3 of 16 drawn starts by the model, Ipopt unbounded, fallback to the best start
#   trust0.2    the same with the trust region |q - q_start| <= 0.2 rad per joint
#   trust0.05   ... 0.05 rad
#   rank        the best-scoring of the 16 drawn starts itself, no optimisation (--solver none)
# and write OUT/table.md (success %, mean +- std over the seeds, one row per variant, plus Naive and the
# default Ours from DATA_DIR's *_naive / *_ours.summary.json when present) and OUT/table.csv.
#   experiments/scripts/selection_ablation.sh [EPISODES=50] [DATA_DIR=out/ours_vs_naive] [OUT=out/selection_ablation]
#     environment: SKILLS="grasp place" ENVS="1 2 3 4 5 6" SEEDS="1 2 3" VARIANTS="paper unbounded trust0.2
#                  trust0.05 rank" WTS=build/default/experiments/wts THREADS=0
#                  LAUNCHER="mpirun -n N" (or srun): the evaluations on N processes (docs/cluster.md)
# A (skill, env, seed) without its model DATA_DIR/<skill>_env<N>_seed<S>_graph_small.wtsm is skipped.
# Resumable: a finished evaluation is kept (eval resumes its .partial); re-run to continue.
set -euo pipefail
EPISODES=${1:-50}
DATA_DIR=${2:-out/ours_vs_naive}
OUT=${3:-out/selection_ablation}
SKILLS=${SKILLS:-"grasp place"}
ENVS=${ENVS:-"1 2 3 4 5 6"}
SEEDS=${SEEDS:-"1 2 3"}
VARIANTS=${VARIANTS:-"paper unbounded trust0.2 trust0.05 rank"}
WTS=${WTS:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
THREADS=${THREADS:-0}
mkdir -p "$OUT"

flags() {
  case $1 in
    paper) echo "--candidates 3 --start-radius 0 --no-fallback" ;;
    unbounded) echo "--start-radius 0" ;;
    trust0.2) echo "--start-radius 0.2" ;;
    trust0.05) echo "--start-radius 0.05" ;;
    rank) echo "--solver none" ;;
    *) echo "$0: unknown variant $1 (paper unbounded trust0.2 trust0.05 rank)" >&2; exit 2 ;;
  esac
}
for v in $VARIANTS; do flags "$v" > /dev/null; done

for skill in $SKILLS; do
  for env in $ENVS; do
    for seed in $SEEDS; do
      model="$DATA_DIR/${skill}_env${env}_seed${seed}_graph_small.wtsm"
      [[ -f "$model" ]] || continue
      for v in $VARIANTS; do
        name="$OUT/${skill}_env${env}_seed${seed}_${v}"
        if [[ ! -s "$name.summary.json" ]]; then
          # shellcheck disable=SC2046
          "${launcher[@]}" "$WTS" eval --method ours --model "$model" $(flags "$v") --skill "$skill" --env "$env" \
            --episodes "$EPISODES" --seed "$seed" --threads "$THREADS" --out "$name.jsonl" 2> "$name.log" |
            tail -n 1 > "$name.summary.json.tmp"
          mv "$name.summary.json.tmp" "$name.summary.json"
        fi
      done
    done
  done
done

/usr/bin/python3 - "$OUT" "$DATA_DIR" "$SKILLS" "$ENVS" "$SEEDS" "$VARIANTS" <<'PY'
import csv, json, pathlib, statistics, sys
out, data = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
skills, envs, seeds, variants = (a.split() for a in sys.argv[3:7])
rows = [("naive", data, "naive"), ("ours (default: trust0.2)", data, "ours")] + [(v, out, v) for v in variants]
rates, episodes = {}, {}
for label, folder, suffix in rows:
    for skill in skills:
        for env in envs:
            for seed in seeds:
                p = folder / f"{skill}_env{env}_seed{seed}_{suffix}.summary.json"
                if p.exists() and p.read_text().strip():
                    s = json.loads(p.read_text())
                    rates.setdefault((label, skill, env), []).append(100.0 * s["success_rate"])
                    episodes[(label, skill, env)] = s["episodes"]

def cell(v):
    if not v:
        return "-"
    return f"{statistics.mean(v):.1f} ± {statistics.stdev(v):.1f}" if len(v) > 1 else f"{v[0]:.1f}"

cols = [(s, e) for e in envs for s in skills]
lines = ["Start selection ablation: success % (mean ± std over the seeds with results; n = seeds).", "",
         "| variant | " + " | ".join(f"env {e} {s}" for s, e in cols) + " |",
         "|---|" + "---|" * len(cols)]
for label, _, _ in rows:
    lines.append(f"| {label} | " + " | ".join(
        f"{cell(rates.get((label, s, e)))} (n={len(rates.get((label, s, e), []))})" for s, e in cols) + " |")
eps = sorted(set(episodes.values()))
lines += ["", f"Episodes per evaluation: {', '.join(map(str, eps)) or '-'}; seeds {' '.join(seeds)}."]
(out / "table.md").write_text("\n".join(lines) + "\n")
with open(out / "table.csv.tmp", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["variant", "skill", "env", "success_pct_per_seed"])
    for (label, skill, env), v in sorted(rates.items()):
        w.writerow([label, skill, env, " ".join(f"{x:.1f}" for x in v)])
(out / "table.csv.tmp").replace(out / "table.csv")
print("\n".join(lines))
PY
