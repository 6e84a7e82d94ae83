#!/usr/bin/env bash
# The table scripts end to end at SCALE=tiny (one skill, evaluated on env type 2, models trained on env
# types 1-3): every table's CSV has its columns and a row per method with results, the methods wts lacks
# print "-", a second run changes nothing (resumable), the figures and the results document (with its cost
# section and paper-scale estimate) are written, and the leave-one-out rule holds: every model a Table 2 or
# 3 evaluation used was trained on datasets of env types 1 and 3 only, and Table 1's on env type 2 only (by
# the datasets' fingerprints recorded in the model header).
#   tests/experiments/tables_test.sh WTS_EXE WORK_DIR
set -euo pipefail
WTS_EXE=$1
WORK=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$ROOT"
export SCALE=tiny SKILLS=grasp ENVS=2 TRAIN_ENVS="1 2 3" THREADS=2 WTS="$WTS_EXE"
for t in 1 2 3; do
  bash "experiments/scripts/table$t.sh" "$WORK/out" > "$WORK/table$t.stdout" 2> "$WORK/table$t.stderr" ||
    { echo "table$t.sh failed:"; tail -n 20 "$WORK/table$t.stderr"; exit 1; }
done
before=$(ls -l --time-style=full-iso "$WORK"/out/models "$WORK"/out/evals "$WORK"/out/data | md5sum)
bash experiments/scripts/table2.sh "$WORK/out" > /dev/null 2> "$WORK/again.stderr"
after=$(ls -l --time-style=full-iso "$WORK"/out/models "$WORK"/out/evals "$WORK"/out/data | md5sum)
[[ "$before" == "$after" ]] || { echo "a second run of table2.sh rebuilt something"; exit 1; }
bash experiments/scripts/figures.sh "$WORK/out" > "$WORK/figures.stdout" 2> "$WORK/figures.stderr" ||
  { echo "figures.sh failed:"; cat "$WORK/figures.stderr"; exit 1; }
/usr/bin/python3 experiments/scripts/results_doc.py "$WORK/out" "$WORK/doc/results.md" > /dev/null ||
  { echo "results_doc.py failed"; exit 1; }
for want in "## Table 1" "## Table 2" "## Table 3" "\`SCALE=paper\`" "images/results/table2_grasp.png"; do
  grep -qF -- "$want" "$WORK/doc/results.md" || { echo "results.md has no '$want'"; exit 1; }
done
for t in 1 2 3; do  # a row in the run hours and one in the SCALE=paper estimate
  rows=$(grep -cF -- "| Table $t | |" "$WORK/doc/results.md" || true)
  [[ $rows == 2 ]] || { echo "results.md has $rows cost rows for Table $t, expected 2"; exit 1; }
done
[[ -s "$WORK/doc/images/results/table3_grasp.png" ]] || { echo "results_doc.py copied no figure"; exit 1; }
# A job array's way: collect shards, then collect (which merges them) and train, then eval shards, then the
# table (which merges them): the same Table 1 as the unsharded run.
for phases in collect eval; do
  for i in 0 1; do
    SHARD=$i/2 PHASES=$phases bash experiments/scripts/table1.sh "$WORK/sharded" > /dev/null 2> "$WORK/shard.stderr" ||
      { echo "SHARD=$i/2 PHASES=$phases failed:"; tail -n 20 "$WORK/shard.stderr"; exit 1; }
  done
  if [[ $phases == collect ]]; then
    PHASES="collect train" bash experiments/scripts/table1.sh "$WORK/sharded" > /dev/null 2> "$WORK/shard.stderr" ||
      { echo "the merge and training after the collect shards failed:"; tail -n 20 "$WORK/shard.stderr"; exit 1; }
  fi
done
bash experiments/scripts/table1.sh "$WORK/sharded" > /dev/null 2> "$WORK/shard.stderr" ||
  { echo "the merge after the eval shards failed:"; tail -n 20 "$WORK/shard.stderr"; exit 1; }
compgen -G "$WORK/sharded/evals/*.shard0of2.jsonl" > /dev/null || { echo "the evaluations were not sharded"; exit 1; }
cmp "$WORK/out/table1.csv" "$WORK/sharded/table1.csv" || { echo "the sharded run gave another Table 1"; exit 1; }
/usr/bin/python3 - "$WORK/out" <<'PY'
import csv, json, pathlib, sys
out = pathlib.Path(sys.argv[1])
expect = {"table1": ["ours"], "table2": ["naive", "generative", "ours-paper", "ours"],
          "table3": ["pointnet-joint", "pointnet-cartesian", "ours-eef", "ours"]}
missing = {"table1": ["bc-eef", "bc-joint"], "table2": ["bc2-eef", "bc2-joint"], "table3": []}
columns = ["method", "skill", "env", "mean", "std", "seeds", "episodes"]
def check(ok, message):
    if not ok:
        print(message)
        sys.exit(1)
for table, methods in expect.items():
    with open(out / f"{table}.csv") as f:
        reader = csv.DictReader(f)
        check(all(c in reader.fieldnames for c in columns), f"{table}.csv columns {reader.fieldnames}")
        rows = list(reader)
    for m in methods:
        r = [x for x in rows if x["method"] == m and x["skill"] == "grasp" and x["env"] == "2"]
        check(len(r) == 1 and r[0]["mean"] != "" and r[0]["seeds"] == "1" and r[0]["episodes"] == "2",
              f"{table}.csv: no result row for {m}: {r}")
        check(0.0 <= float(r[0]["mean"]) <= 100.0, f"{table}.csv: {m} mean {r[0]['mean']}")
    for m in missing[table]:
        r = [x for x in rows if x["method"] == m]
        check(all(x["mean"] == "" for x in r), f"{table}.csv: {m} has a result: {r}")
    md = (out / f"{table}.md").read_text()
    check("paper: " in md, f"{table}.md has no paper rows")
for skill_fig in ["table1_grasp", "table2_grasp", "table3_grasp"]:
    for ext in ["png", "pdf"]:
        p = out / "figures" / f"{skill_fig}.{ext}"
        check(p.exists() and p.stat().st_size > 1000, f"no figure {p}")
# Leave one env type out: the datasets behind every evaluated model, by fingerprint.
env_of = {}
for s in (out / "data").glob("*.h5.summary.json"):
    j = json.loads(s.read_text())
    env_of[j["fingerprint"]] = j["env"]
check(len(env_of) == 3, f"expected datasets of env types 1-3, got {sorted(env_of.values())}")
evals = 0
for s in sorted((out / "evals").glob("*.summary.json")):
    j = json.loads(s.read_text())
    if "model" not in j:
        continue
    evals += 1
    with open(j["model"], "rb") as f:
        header = json.loads(f.readline())
    envs = sorted(env_of[d["fingerprint"]] for d in header["extra"]["data"]["datasets"])
    want = [2] if "_env_" in s.name else [1, 3]
    check(envs == want, f"{s.name}: model {j['model']} trained on env types {envs}, expected {want}")
check(evals == 7, f"expected 7 evaluations with a model, found {evals}")
print("tables: ok")
PY
