#!/usr/bin/python3
"""How repeatable rollout labels are, and how many scenes have a successful start at all.

    experiments/scripts/label_repeatability.py A.h5 [B.h5]

A and B: datasets of `wts collect` with the same --skill, --env, --scenes, --configs-per-scene and --seed,
B with another --skill-noise-salt (the same scenes, clouds and starts; only the skill's wrist noise differs).
Prints one JSON line:
  samples, positive_rate         over A's viewing starts (facing-away negatives left out)
  agreement                      fraction of starts whose label is the same in A and B (needs B)
  flip_rate_given_positive       of A's successes, the fraction that fail in B (needs B)
  scenes, scenes_with_success    scenes with at least one successful start in A: what a perfect choice
                                 among that many drawn starts could reach
  best_of_n                      for n = 1, 3, 10, 16 and all starts: the expected success of the best of n
                                 starts drawn without replacement from a scene's starts, for an oracle that
                                 knows A's labels (mean over scenes; n = 1 is a random start, i.e. Naive)
  best_of_n_replayed             the same oracle's pick (a random A-success among the n, else a random
                                 start) run again, judged by B's label: what knowing past outcomes buys when
                                 the skill's wrist noise is drawn anew (needs B)
Needs Debian's python3-h5py and python3-numpy (bash scripts/setup.sh --analysis). Errors: one line, exit 2.
"""
import json
import sys
from math import comb


def fail(message):
    print(f"label_repeatability.py: {message}", file=sys.stderr)
    sys.exit(2)


try:
    import h5py
    import numpy as np
except ImportError as e:
    fail(f"{e.name} is missing: run bash scripts/setup.sh --analysis (Debian's python3-h5py, python3-numpy)")


def read(path):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: not a readable HDF5 dataset ({e})")
    if "scenes" not in f:
        fail(f"{path}: no /scenes group (not a wts collect dataset)")
    out = {}
    for name, g in f["scenes"].items():
        if "label" not in g or "q" not in g or "reason" not in g:
            fail(f"{path}: /scenes/{name}: missing label, q or reason")
        reasons = [r.decode() if isinstance(r, bytes) else str(r) for r in g["reason"][()]]
        keep = np.array([r != "facing_away" for r in reasons], dtype=bool)
        out[name] = (np.asarray(g["q"][()])[keep], np.asarray(g["label"][()])[keep].astype(int))
    return out


def best_of(labels, n):
    """Expected max of n labels drawn without replacement (1 if any of them is a success)."""
    m, k = len(labels), int(labels.sum())
    n = min(n, m)
    return 1.0 - comb(m - k, n) / comb(m, n)


def main(argv):
    if len(argv) not in (2, 3):
        fail("usage: label_repeatability.py A.h5 [B.h5]")
    a = read(argv[1])
    b = read(argv[2]) if len(argv) == 3 else None
    samples = positives = same = compared = flips = 0
    scene_best = {n: [] for n in (1, 3, 10, 16, "all")}
    replayed = {n: [] for n in scene_best}
    with_success = 0
    for name, (q, y) in sorted(a.items()):
        if len(y) == 0:
            continue
        samples += len(y)
        positives += int(y.sum())
        with_success += int(y.sum() > 0)
        for n in scene_best:
            scene_best[n].append(best_of(y, len(y) if n == "all" else n))
        if b is not None:
            if name not in b:
                fail(f"{argv[2]}: no /scenes/{name}, which {argv[1]} has (not the same collection)")
            qb, yb = b[name]
            if qb.shape != q.shape or not np.array_equal(qb, q):
                fail(f"{argv[2]}: /scenes/{name}: other starts than {argv[1]} (collect both with the same settings)")
            pos, neg = y == 1, y == 0
            again_pos = float(yb[pos].mean()) if pos.any() else 0.0
            again_neg = float(yb[neg].mean()) if neg.any() else 0.0
            for n in replayed:
                p_any = best_of(y, len(y) if n == "all" else n)
                replayed[n].append(p_any * again_pos + (1.0 - p_any) * again_neg)
            same += int((yb == y).sum())
            compared += len(y)
            flips += int(((y == 1) & (yb == 0)).sum())
    if samples == 0:
        fail(f"{argv[1]}: no viewing starts")
    out = {"samples": samples, "positive_rate": positives / samples}
    if b is not None:
        out["agreement"] = same / compared
        out["flip_rate_given_positive"] = flips / positives if positives else None
    out["scenes"] = len(scene_best[1])
    out["scenes_with_success"] = with_success / len(scene_best[1])
    out["best_of_n"] = {str(n): float(np.mean(v)) for n, v in scene_best.items()}
    if b is not None:
        out["best_of_n_replayed"] = {str(n): float(np.mean(v)) for n, v in replayed.items()}
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv)
