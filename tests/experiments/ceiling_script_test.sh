#!/usr/bin/env bash
# experiments/scripts/ceiling.sh end to end at SCALE=tiny on env type 1, both skills: ceiling.md has a table
# per skill with the env-1 row, ceiling_table.py's numbers are the `wts ceiling` summaries' (the same
# definitions computed twice), a second run reruns no cell, and a bad SCALE is one line, exit 2.
#   tests/experiments/ceiling_script_test.sh WTS_EXE WORK_DIR
set -euo pipefail
WTS_EXE=$1
WORK=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$ROOT"
export SCALE=tiny ENVS=1 THREADS=2 WTS="$WTS_EXE"
bash experiments/scripts/ceiling.sh "$WORK/out" > "$WORK/stdout" 2> "$WORK/stderr" ||
  { echo "ceiling.sh failed:"; tail -n 20 "$WORK/stderr"; exit 1; }
before=$(ls -l --time-style=full-iso "$WORK/out" | grep -v ceiling.md | md5sum)
bash experiments/scripts/ceiling.sh "$WORK/out" > /dev/null 2> "$WORK/again.stderr"
after=$(ls -l --time-style=full-iso "$WORK/out" | grep -v ceiling.md | md5sum)
[[ "$before" == "$after" ]] || { echo "a second run of ceiling.sh reran a cell"; exit 1; }
[[ ! -s "$WORK/again.stderr" ]] || { echo "a second run of ceiling.sh ran wts:"; cat "$WORK/again.stderr"; exit 1; }
if SCALE=huge bash experiments/scripts/ceiling.sh "$WORK/bad" > /dev/null 2> "$WORK/bad.stderr"; then
  echo "SCALE=huge was accepted"; exit 1
fi
[[ $(wc -l < "$WORK/bad.stderr") == 1 ]] && grep -q "SCALE=huge" "$WORK/bad.stderr" ||
  { echo "SCALE=huge: expected one error line:"; cat "$WORK/bad.stderr"; exit 1; }
/usr/bin/python3 - "$WORK/out" "$ROOT/experiments/scripts" <<'PY'
import json, pathlib, sys
out, scripts = pathlib.Path(sys.argv[1]), sys.argv[2]
sys.path.insert(0, scripts)
import ceiling_table
def check(ok, message):
    if not ok:
        print(message)
        sys.exit(1)
md = (out / "ceiling.md").read_text()
for skill in ("grasp", "place"):
    check(f"## {skill}" in md, f"ceiling.md has no {skill} table:\n{md}")
    cells = sorted(out.glob(f"{skill}_env1_*.jsonl"))
    check(len(cells) == 1, f"{skill}: cells {cells}")
    summary = json.loads(cells[0].with_suffix(".summary.json").read_text())
    stats = ceiling_table.cell_stats(ceiling_table.read_cell(cells[0]))
    check(stats["episodes"] == summary["episodes"] == 2, f"{skill}: episodes {stats['episodes']}")
    for key in ("ceiling_rate", "any_success_rate", "mean_start_success", "repeatability"):
        a, b = stats[key], summary[key]
        check((a is None and b is None) or abs(a - b) < 1e-12, f"{skill}: {key} {a} != the summary's {b}")
    check(dict(stats["failures"]) == summary["failures"], f"{skill}: failures {dict(stats['failures'])}")
    section = md.split(f"## {skill}\n")[1].split("\n## ")[0]
    row = [l for l in section.splitlines() if l.startswith("| 1 |")]
    check(len(row) == 1 and f"| {100 * summary['ceiling_rate']:.1f} |" in row[0], f"{skill}: row {row}")
PY
echo "ceiling.sh: ok"
