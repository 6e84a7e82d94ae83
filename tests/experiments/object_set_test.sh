#!/usr/bin/env bash
# experiments/scripts/object_set.sh end to end at SCALE=tiny: object_set.csv has the four rows (Naive and Ours
# on seen and unseen objects) with their columns and episode counts, the model records the object set's train
# split in its datasets' settings, every evaluation's settings name its split, and a second run reruns nothing.
#   tests/experiments/object_set_test.sh WTS_EXE WORK_DIR
set -euo pipefail
WTS_EXE=$1
WORK=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$ROOT"
export SCALE=tiny THREADS=2 OBJECTS=20 WTS="$WTS_EXE"
bash experiments/scripts/object_set.sh "$WORK/out" > "$WORK/stdout" 2> "$WORK/stderr" ||
  { echo "object_set.sh failed:"; tail -n 20 "$WORK/stderr"; exit 1; }
before=$(ls -l --time-style=full-iso "$WORK/out" | grep -v "object_set\.\(md\|csv\)" | md5sum)
bash experiments/scripts/object_set.sh "$WORK/out" > /dev/null 2> "$WORK/again.stderr"
after=$(ls -l --time-style=full-iso "$WORK/out" | grep -v "object_set\.\(md\|csv\)" | md5sum)
[[ "$before" == "$after" ]] || { echo "a second run of object_set.sh reran a step"; exit 1; }
[[ ! -s "$WORK/again.stderr" ]] || { echo "a second run of object_set.sh ran wts:"; cat "$WORK/again.stderr"; exit 1; }
/usr/bin/python3 - "$WORK/out" <<'PY'
import csv, json, pathlib, sys
out = pathlib.Path(sys.argv[1])
def check(ok, message):
    if not ok:
        print(message)
        sys.exit(1)
rows = list(csv.DictReader((out / "object_set.csv").open()))
check({(r["method"], r["split"]) for r in rows} == {(m, s) for m in ("naive", "ours") for s in ("train", "eval")},
      f"rows {rows}")
for r in rows:
    check(set(r) == {"method", "split", "skill", "env", "mean", "std", "seeds", "episodes"}, f"columns {list(r)}")
    check(r["episodes"] == "2" and r["seeds"] == "1" and 0 <= float(r["mean"]) <= 100, f"row {r}")
for split in ("train", "eval"):
    cell = out / f"ours_{split}_grasp_env2_seed1_n2.jsonl"
    summary = json.loads(cell.with_suffix(".jsonl.summary.json").read_text())
    check(summary.get("object_set", {}).get("split") == split, f"{cell.name}: summary {summary}")
check((out / "objects" / "check.txt").stat().st_size > 0, "no objects/check.txt")
PY
echo "object_set.sh: ok"
