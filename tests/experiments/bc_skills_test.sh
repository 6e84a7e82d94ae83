#!/usr/bin/env bash
# experiments/scripts/bc_skills.sh end to end on tiny settings (3 grasp demonstrations, a tiny policy, one
# epoch, 2 episodes): every file is written, the table has its row, and a second run changes nothing.
#   tests/experiments/bc_skills_test.sh WTS_EXE WORK_DIR
set -euo pipefail
WTS_EXE=$1
WORK=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$ROOT"
echo '{"m1": 32, "k1": 8, "sa1": [8, 16], "m2": 8, "k2": 8, "sa2": [16, 32], "global": [32, 32], "hidden": 16}' \
  > "$WORK/tiny.json"
export SKILLS=grasp DEMOS=3 EPOCHS=1 EPISODES=2 THREADS=2 CONFIG="$WORK/tiny.json" WTS="$WTS_EXE"
bash experiments/scripts/bc_skills.sh "$WORK/out" > "$WORK/stdout" 2> "$WORK/stderr" ||
  { echo "bc_skills.sh failed:"; tail -n 20 "$WORK/stderr"; exit 1; }
for f in grasp_demos.h5 grasp_demos.json grasp_policy.wtsp grasp_policy.train.json grasp_scripted_env1.jsonl \
         grasp_bc_env1.jsonl grasp_bc_env1.jsonl.summary.json bc_skills.md; do
  [[ -s "$WORK/out/$f" ]] || { echo "missing or empty: $f"; exit 1; }
done
grep -q '^| grasp | [0-9.]* % of 2 | [0-9.]* % of 2 ' "$WORK/out/bc_skills.md" ||
  { echo "no grasp row in bc_skills.md:"; cat "$WORK/out/bc_skills.md"; exit 1; }
before=$(ls -l --time-style=full-iso "$WORK/out" | grep -v bc_skills.md | md5sum)
bash experiments/scripts/bc_skills.sh "$WORK/out" > /dev/null 2> "$WORK/again.stderr"
after=$(ls -l --time-style=full-iso "$WORK/out" | grep -v bc_skills.md | md5sum)
[[ "$before" == "$after" ]] || { echo "a second run rebuilt something"; exit 1; }
echo "bc_skills.sh: ok"
