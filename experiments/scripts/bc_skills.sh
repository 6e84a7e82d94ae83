#!/usr/bin/env bash
# Behaviour-cloned skills on the open table (docs/skills.md): for each skill, expert demonstrations, a policy
# trained on them, and the scripted and the behaviour-cloned skill evaluated on the same open-table episodes
# (Naive start selection: a random collision-free viewing configuration, the skill's own rate there).
#   experiments/scripts/bc_skills.sh OUT
#     environment: SKILLS="grasp place" DEMOS=1000 (the paper's) DEMO_SEED=1 EPOCHS=20 LR=1e-4 (the paper's)
#                  BETA=1e-3 (the paper's) CONFIG= (a PolicyConfig JSON file; empty = the paper's network)
#                  EPISODES=200 EVAL_SEED=1 THREADS=0 WTS=build/default/experiments/wts
# Files: OUT/<skill>_demos.h5, OUT/<skill>_policy.wtsp (+ .train.json), OUT/<skill>_{scripted,bc}_env1.jsonl
# (+ .summary.json), and OUT/bc_skills.md, the table. Every step is skipped when its output exists, so a rerun
# continues a killed one (demos and eval resume inside a step too).
set -euo pipefail
OUT=${1:?usage: bc_skills.sh OUT}
SKILLS=${SKILLS:-"grasp place"}
DEMOS=${DEMOS:-1000}
DEMO_SEED=${DEMO_SEED:-1}
EPOCHS=${EPOCHS:-20}
LR=${LR:-1e-4}
BETA=${BETA:-1e-3}
CONFIG=${CONFIG:-}
EPISODES=${EPISODES:-200}
EVAL_SEED=${EVAL_SEED:-1}
THREADS=${THREADS:-0}
WTS=${WTS:-build/default/experiments/wts}
mkdir -p "$OUT"
config_flag=()
[[ -n "$CONFIG" ]] && config_flag=(--config "$CONFIG")

run() {  # OUTPUT SUMMARY COMMAND...: the command unless OUTPUT exists, its stdout's last line to SUMMARY
  local out=$1 summary=$2
  shift 2
  [[ -f "$out" ]] && return 0
  echo "bc_skills: $*" >&2
  "$@" > "$summary.tmp"
  tail -n 1 "$summary.tmp" > "$summary" && rm -f "$summary.tmp"
}

for skill in $SKILLS; do
  run "$OUT/${skill}_demos.h5" "$OUT/${skill}_demos.json" \
    "$WTS" demos --skill "$skill" --count "$DEMOS" --seed "$DEMO_SEED" --threads "$THREADS" --out "$OUT/${skill}_demos.h5"
  run "$OUT/${skill}_policy.wtsp" "$OUT/${skill}_policy.train.json" \
    "$WTS" train-policy --data "$OUT/${skill}_demos.h5" "${config_flag[@]}" --epochs "$EPOCHS" --lr "$LR" \
    --beta "$BETA" --seed "$DEMO_SEED" --threads "$THREADS" --out "$OUT/${skill}_policy.wtsp"
  for kind in scripted bc; do
    policy=scripted
    [[ $kind == bc ]] && policy="$OUT/${skill}_policy.wtsp"
    results="$OUT/${skill}_${kind}_env1.jsonl"
    run "$results" "$results.summary.json" \
      "$WTS" eval --method naive --skill "$skill" --env 1 --episodes "$EPISODES" --seed "$EVAL_SEED" \
      --threads "$THREADS" --skill-policy "$policy" --out "$results"
  done
done

/usr/bin/env python3 - "$OUT" $SKILLS <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
paper = {"grasp": "81.1-82.6", "place": "91.0-93.0"}
rows = ["| skill | scripted | behaviour-cloned | paper's BC skill | demonstrations (expert success per scene) | "
        "policy: epochs, best, val pose loss, fires early, misses the end |", "|---|---|---|---|---|---|"]
for skill in sys.argv[2:]:
    rate = {}
    for kind in ("scripted", "bc"):
        s = json.loads((out / f"{skill}_{kind}_env1.jsonl.summary.json").read_text())
        rate[kind] = f"{100.0 * s['successes'] / s['episodes']:.1f} % of {s['episodes']}"
        if kind == "bc":
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items(), key=lambda kv: -kv[1])[:3])
    d = json.loads((out / f"{skill}_demos.json").read_text())
    t = json.loads((out / f"{skill}_policy.train.json").read_text())
    best = next(e for e in t["summary"]["epochs"] if e["epoch"] == t["summary"]["best_epoch"])
    rows.append(f"| {skill} | {rate['scripted']} | {rate['bc']} ({fails}) | {paper[skill]} % | "
                f"{d['successful']} ({100.0 * d['expert_success_rate']:.0f} %) | {len(t['summary']['epochs'])}, "
                f"{t['summary']['best_epoch']}, {best['val_pose']:.5f}, {best['val_fires_early']:.2f}, "
                f"{best['val_misses_last']:.2f} |")
text = "\n".join(rows) + "\n"
(out / "bc_skills.md").write_text(text)
print(text, end="")
PY
