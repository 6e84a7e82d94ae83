#!/usr/bin/env bash
# Ours and Naive on objects seen and unseen in training: an object set of meshes written by `wts objects
# export` (the procedural kinds, each with its own dimensions), split by its names' hash (docs/cli.md
# "--objects-split": a fifth held out), datasets collected and the affordance model trained on the train split
# only, both methods evaluated on scenes whose objects are the train split (seen) and the eval split (unseen).
# Then OUT/object_set.md and OUT/object_set.csv (method,split,skill,env,mean,std,seeds,episodes).
#   SCALE=tiny|small experiments/scripts/object_set.sh [OUT=out/object_set]
# Scale (SCALE, default small):
#   tiny   1 seed, 3 scenes x 4 starts, 1 epoch, 2 episodes per cell: a smoke test (CI)
#   small  3 seeds, 50 scenes x 10 starts, 15 epochs, 34 episodes per cell and seed (the tables' small)
# Environment (overrides): SKILL=grasp ENV=2 SEEDS="1 2 3" OBJECTS=30 (meshes exported) USE=both (the set's
#   objects as targets, obstacles or both) THREADS=0 WTS=build/default/experiments/wts
# The object set is OUT/objects (exported once, its `wts objects check` report beside it); the model is the
# tables' Ours recipe (experiments/scripts/tables.py "graph-messages"). Every step's output is kept and a
# finished one is skipped: a rerun resumes (an interrupted collect, train or eval resumes from its .partial).
set -euo pipefail
OUT=${1:-out/object_set}
SCALE=${SCALE:-small}
case "$SCALE" in
  tiny) seeds="1" scenes=3 configs=4 epochs=1 episodes=2 ;;
  small) seeds="1 2 3" scenes=50 configs=10 epochs=15 episodes=34 ;;
  *) echo "object_set.sh: SCALE=$SCALE: expected tiny or small" >&2; exit 2 ;;
esac
SEEDS=${SEEDS:-$seeds}
SKILL=${SKILL:-grasp}
ENV=${ENV:-2}
OBJECTS=${OBJECTS:-30}
USE=${USE:-both}
THREADS=${THREADS:-0}
WTS=${WTS:-build/default/experiments/wts}
[[ -x "$WTS" ]] || { echo "object_set.sh: WTS=$WTS: not an executable (build wts first)" >&2; exit 2; }
mkdir -p "$OUT"
set_dir="$OUT/objects"
if [[ ! -f "$set_dir/check.txt" ]]; then
  rm -rf "$set_dir"
  "$WTS" objects export "$set_dir" --count "$OBJECTS" --seed 1 > /dev/null
  "$WTS" objects check "$set_dir" --threads "$THREADS" > "$set_dir/check.txt.tmp"
  mv "$set_dir/check.txt.tmp" "$set_dir/check.txt"
fi
objects=(--objects "$set_dir" --objects-use "$USE")
# run OUTPUT_FILE LOG wts-args...: skipped when OUTPUT_FILE exists; the last stdout line is the summary.
run() {
  local out=$1 log=$2
  shift 2
  [[ -f "$out" ]] && return 0
  echo "object_set.sh: wts $1 -> $out" >&2
  if ! "$WTS" "$@" < /dev/null > "$out.summary.json.tmp" 2> "$log"; then
    echo "object_set.sh: wts $1 failed; $log:" >&2
    tail -n 5 "$log" >&2
    exit 1
  fi
  tail -n 1 "$out.summary.json.tmp" > "$out.summary.json"
  rm -f "$out.summary.json.tmp"
}
tag="${SKILL}_env${ENV}_s${scenes}x${configs}_e${epochs}"
cells=()
for seed in $SEEDS; do
  data="$OUT/data_${SKILL}_env${ENV}_seed${seed}_s${scenes}x${configs}.h5"
  run "$data" "$data.log" collect --skill "$SKILL" --env "$ENV" --scenes "$scenes" \
    --configs-per-scene "$configs" --seed "$seed" --threads "$THREADS" "${objects[@]}" --objects-split train \
    --out "$data"
  model="$OUT/ours_${tag}_seed${seed}.wtsm"
  run "$model" "$model.log" train --data "$data" --model graph --preset small --lr 1e-3 --position-messages \
    --batch 32 --select auc --keypoints links --epochs "$epochs" --seed "$seed" --threads "$THREADS" \
    --out "$model" --resume
  for split in train eval; do
    for method in naive ours; do
      cell="$OUT/${method}_${split}_${SKILL}_env${ENV}_seed${seed}_n${episodes}.jsonl"
      flags=(--method "$method")
      [[ "$method" == ours ]] && flags+=(--model "$model")
      run "$cell" "$cell.log" eval "${flags[@]}" --skill "$SKILL" --env "$ENV" --episodes "$episodes" \
        --seed "$seed" --threads "$THREADS" "${objects[@]}" --objects-split "$split" --out "$cell"
      cells+=("$cell")
    done
  done
done
/usr/bin/python3 - "$OUT" "$SKILL" "$ENV" "${cells[@]}" <<'PY'
import csv, io, json, os, pathlib, statistics, sys
out, skill, env, cells = pathlib.Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4:]
rates = {}  # (method, split) -> [(success rate, episodes)] per seed
for cell in cells:
    name = pathlib.Path(cell).name
    method, split = name.split("_")[0], name.split("_")[1]
    lines = [json.loads(l) for l in pathlib.Path(cell).read_text().splitlines() if l.strip()]
    n = len(lines)
    rates.setdefault((method, split), []).append((sum(bool(l["success"]) for l in lines) / n, n))
check = (out / "objects" / "check.txt").read_text()
rows = []
for (method, split), values in sorted(rates.items(), key=lambda kv: (kv[0][1] != "train", kv[0][0])):
    pct = [100 * r for r, _ in values]
    mean = statistics.fmean(pct)
    std = statistics.stdev(pct) if len(pct) > 1 else 0.0
    rows.append({"method": method, "split": split, "skill": skill, "env": env, "mean": round(mean, 1),
                 "std": round(std, 1), "seeds": len(values), "episodes": sum(n for _, n in values)})
text = io.StringIO()
writer = csv.DictWriter(text, fieldnames=list(rows[0]))
writer.writeheader()
writer.writerows(rows)
md = [f"# Seen and unseen objects: {skill}, env {env}", "",
      "Success % over evaluation episodes, mean ± sample std over seeds. The model is trained on scenes of the",
      "train split's objects only; `seen` scenes draw their objects from the train split, `unseen` from the",
      "eval split. The object set: `wts objects export` meshes, `objects/check.txt` the check per object.", "",
      "| method | objects | success % | seeds | episodes |", "|---|---|---|---|---|"]
for r in rows:
    md.append(f"| {r['method']} | {'seen' if r['split'] == 'train' else 'unseen'} | {r['mean']:.1f} ± {r['std']:.1f} "
              f"| {r['seeds']} | {r['episodes']} |")
for path, body in ((out / "object_set.csv", text.getvalue()), (out / "object_set.md", "\n".join(md) + "\n")):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(body)
    os.replace(tmp, path)
print("\n".join(md))
PY
