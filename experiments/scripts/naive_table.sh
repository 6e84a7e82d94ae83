#!/usr/bin/env bash
# The Naive baseline's success per env type and skill (paper, Table 2 row "Naive"), with its failure reasons.
#   experiments/scripts/naive_table.sh [EPISODES=200] [SEED=1] [OUT=out/naive] [WTS=build/default/experiments/wts]
#     environment: SKILLS="grasp place" (e.g. SKILLS=place to redo only the place row; the table shows every
#     summary in OUT), THREADS=0 (every core), LAUNCHER="mpirun -n N" (or srun: the evaluations on N
#     processes, docs/cluster.md)
# Runs `wts eval --method naive` for env 1..6 x {grasp, place} (resumable: re-run to continue), then writes
# OUT/table.md from the summaries. Evaluation scenes are oracle-validated and disjoint from training seeds.
set -euo pipefail
EPISODES=${1:-200}
SEED=${2:-1}
OUT=${3:-out/naive}
WTS=${4:-build/default/experiments/wts}
read -ra launcher <<< "${LAUNCHER:-}"  # e.g. LAUNCHER="mpirun -n 16" or "srun" (docs/cluster.md)
mkdir -p "$OUT"
SKILLS=${SKILLS:-"grasp place"}
THREADS=${THREADS:-0}
for skill in $SKILLS; do
  for env in 1 2 3 4 5 6; do
    f="$OUT/${skill}_env${env}.jsonl"
    if [[ ! -f "$OUT/${skill}_env${env}.summary.json" ]]; then
      "${launcher[@]}" "$WTS" eval --method naive --skill "$skill" --env "$env" --episodes "$EPISODES" --seed "$SEED" \
        --threads "$THREADS" --out "$f" 2>/dev/null | tail -n 1 > "$OUT/${skill}_env${env}.summary.json.tmp"
      mv "$OUT/${skill}_env${env}.summary.json.tmp" "$OUT/${skill}_env${env}.summary.json"
    fi
  done
done
/usr/bin/python3 - "$OUT" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
rows = {}
for p in sorted(out.glob("*.summary.json")):
    s = json.loads(p.read_text())
    rows[(s["skill"], s["env"])] = s
lines = ["| skill | " + " | ".join(f"env {e}" for e in range(1, 7)) + " |", "|---" * 7 + "|"]
for skill in ("grasp", "place"):
    cells = []
    for e in range(1, 7):
        s = rows.get((skill, e))
        cells.append(f"{100 * s['success_rate']:.1f} ({s['episodes']})" if s else "-")
    lines.append(f"| {skill} | " + " | ".join(cells) + " |")
lines.append("")
lines.append("Failure reasons (count over the episodes of each cell):")
lines.append("")
for (skill, e), s in sorted(rows.items()):
    top = sorted(s["failures"].items(), key=lambda kv: -kv[1])
    lines.append(f"- {skill} env {e}: " + ", ".join(f"{k} {v}" for k, v in top))
text = "\n".join(lines) + "\n"
(out / "table.md").write_text(text)
print(text)
PY
