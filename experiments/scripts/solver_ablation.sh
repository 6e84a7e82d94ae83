#!/usr/bin/env bash
# Ipopt vs Ceres for the paper's method: `wts eval --method ours --solver ipopt` and `--solver ceres`
# with one affordance model on the same evaluation episodes (same --seed and --episodes: the same scenes and
# the same viewing starts), then OUT/table.md: per env type and solver, success %, the median logit reached,
# the median worst constraint violation, and the solve time's median and 90th percentile (all from each
# episode's "method_detail", methods/ours.cpp OursDetail::ToJson: "logit", "max_violation", "solve_ms"; the
# medians over the episodes that report the value).
#   experiments/scripts/solver_ablation.sh MODEL [SKILL=grasp] [EPISODES=50] [SEED=1] [OUT=out/solver_ablation]
#     environment: ENVS="1 2 3 4 5 6" WTS=build/default/experiments/wts LAUNCHER="mpirun -n N" (or srun: the evaluations on N
#                  processes, docs/cluster.md) THREADS=0 (every core; the solve times
#                  are per episode, so fewer threads than cores give cleaner timings)
# Resumable: a finished evaluation is kept (eval resumes its .partial); re-run to continue.
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: $0 MODEL.wtsm [SKILL=grasp] [EPISODES=50] [SEED=1] [OUT=out/solver_ablation]" >&2
  exit 2
fi
MODEL=$1
SKILL=${2:-grasp}
EPISODES=${3:-50}
SEED=${4:-1}
OUT=${5:-out/solver_ablation}
ENVS=${ENVS:-"1 2 3 4 5 6"}
WTS=${WTS:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
THREADS=${THREADS:-0}
if [[ ! -f "$MODEL" ]]; then
  echo "$0: MODEL $MODEL: no such file" >&2
  exit 2
fi
mkdir -p "$OUT"
for env in $ENVS; do
  for solver in ipopt ceres; do
    name="$OUT/${SKILL}_env${env}_${solver}"
    if [[ ! -s "$name.summary.json" ]]; then
      "${launcher[@]}" "$WTS" eval --method ours --model "$MODEL" --solver "$solver" --skill "$SKILL" --env "$env" \
        --episodes "$EPISODES" --seed "$SEED" --threads "$THREADS" --out "$name.jsonl" 2> "$name.log" |
        tail -n 1 > "$name.summary.json.tmp"
      mv "$name.summary.json.tmp" "$name.summary.json"
    fi
  done
done

/usr/bin/python3 - "$OUT" "$SKILL" "$ENVS" "$MODEL" "$SEED" <<'PY'
import json, math, pathlib, statistics, sys
out, skill, envs, model, seed = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3].split(), sys.argv[4], sys.argv[5]

def percentile(v, p):  # linear interpolation between closest ranks (numpy's default)
    v = sorted(v)
    if not v:
        return None
    x = (len(v) - 1) * p / 100.0
    lo, hi = math.floor(x), math.ceil(x)
    return v[lo] + (v[hi] - v[lo]) * (x - lo)

def numbers(details, key):
    return [d[key] for d in details if isinstance(d.get(key), (int, float)) and math.isfinite(d[key])]

def f(x, digits):
    return "-" if x is None else f"{x:.{digits}f}"

lines = [f"Solver ablation: model {model}, skill {skill}, evaluation seed {seed}.", "",
         "| env | solver | episodes | success % | median logit | median worst violation | solve ms median | solve ms p90 |",
         "|---" * 8 + "|"]
for env in envs:
    for solver in ("ipopt", "ceres"):
        p = out / f"{skill}_env{env}_{solver}.jsonl"
        if not p.exists():
            continue
        rows = [json.loads(l) for l in p.read_text().splitlines() if l.strip()]
        rows = [r for r in rows if "episode" in r]  # (a sharded run's settings line is not an episode)
        details = [r["method_detail"] for r in rows if isinstance(r.get("method_detail"), dict)]
        success = 100.0 * sum(1 for r in rows if r.get("success")) / len(rows) if rows else None
        logit, violation, ms = numbers(details, "logit"), numbers(details, "max_violation"), numbers(details, "solve_ms")
        lines.append(f"| {env} | {solver} | {len(rows)} | {f(success, 1)} | {f(percentile(logit, 50), 2)} | "
                     f"{f(percentile(violation, 50), 4)} | {f(percentile(ms, 50), 1)} | {f(percentile(ms, 90), 1)} |")
text = "\n".join(lines) + "\n"
(out / "table.md").write_text(text)
print(text, end="")
PY
