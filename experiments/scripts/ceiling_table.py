#!/usr/bin/python3
"""The ceiling tables: one per skill, from `wts ceiling` results files (written by ceiling.sh).

    experiments/scripts/ceiling_table.py OUT.md TITLE RESULTS.jsonl...

Each RESULTS.jsonl is one cell (one skill and env type): the episode lines of `wts ceiling`. Per cell, over
its episodes (the same definitions as `wts ceiling`'s summary line):
  ceiling %         scenes with a start succeeding in at least ceil(0.8 R) of its R replays (4 of 5)
  any success %     scenes with a start succeeding at least once
  random start %    the mean over scenes of the mean success of their starts: a random start, i.e. Naive
  repeatability %   of the starts with a success, those succeeding in all R replays
  failure reasons   the most frequent over all replays, with their counts; object indices are dropped
                    (skill_collision:left_finger:obstacle_3 counts as skill_collision:left_finger:obstacle)
Writes OUT.md atomically (the title line, then a table per skill) and prints it. Standard library only.
Errors: one line, exit 2.
"""
import collections
import json
import os
import re
import sys


def fail(message):
    print(f"ceiling_table.py: {message}", file=sys.stderr)
    sys.exit(2)


def read_cell(path):
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    episodes = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            j = json.loads(line)
        except json.JSONDecodeError:
            fail(f"{path}: line {n}: not JSON")
        if "eval_settings" in j:  # a shard's settings line
            continue
        if j.get("method") != "ceiling" or not isinstance(j.get("starts"), list):
            fail(f"{path}: line {n}: not a wts ceiling episode line")
        episodes.append(j)
    if not episodes:
        fail(f"{path}: no episodes")
    keys = {(e["task"], e["env"], e["replays"]) for e in episodes}
    if len(keys) != 1:
        fail(f"{path}: episodes of more than one skill, env type or replay count: {sorted(keys)}")
    return episodes


def cell_stats(episodes):
    replays = episodes[0]["replays"]
    n = len(episodes)
    with_success = always = 0
    start_success = 0.0
    failures = collections.Counter()
    for e in episodes:
        starts = e["starts"]
        for s in starts:
            k = s["successes"]
            with_success += k > 0
            always += k == replays
            failures.update({(r or "unknown"): c for r, c in s["reasons"].items()})
        if starts:
            start_success += sum(s["successes"] / replays for s in starts) / len(starts)
    return {
        "skill": episodes[0]["task"],
        "env": episodes[0]["env"],
        "episodes": n,
        "replays": replays,
        "starts": sum(len(e["starts"]) for e in episodes),
        "ceiling_rate": sum(bool(e["ceiling"]) for e in episodes) / n,
        "any_success_rate": sum(bool(e["any_success"]) for e in episodes) / n,
        "mean_start_success": start_success / n,
        "repeatability": always / with_success if with_success else None,
        "failures": failures,
    }


def grouped(failures):
    """Failure counts with the objects' indices dropped (obstacle_3 -> obstacle, shelf_7 -> shelf)."""
    out = collections.Counter()
    for reason, n in failures.items():
        parts = reason.split(":")
        if len(parts) == 3:  # stage:link:object
            parts[2] = re.sub(r"_[0-9]+$", "", parts[2])
        out[":".join(parts)] += n
    return out


def percent(x):
    return "-" if x is None else f"{100 * x:.1f}"


def main(argv):
    if len(argv) < 4:
        fail("usage: ceiling_table.py OUT.md TITLE RESULTS.jsonl...")
    out, title, paths = argv[1], argv[2], argv[3:]
    cells = {}
    for p in paths:
        c = cell_stats(read_cell(p))
        if (c["skill"], c["env"]) in cells:
            fail(f"{p}: a second cell for {c['skill']} env {c['env']}")
        cells[(c["skill"], c["env"])] = c
    lines = [f"# Ceiling of start selection ({title})", ""]
    for skill in ("grasp", "place"):
        rows = sorted((c for (s, _), c in cells.items() if s == skill), key=lambda c: c["env"])
        if not rows:
            continue
        lines += [f"## {skill}", "",
                  "| env | episodes | ceiling % | any success % | random start % | repeatability % | top failure reasons (replays) |",
                  "|---|---|---|---|---|---|---|"]
        for c in rows:
            top = ", ".join(f"{r} {k}" for r, k in sorted(grouped(c["failures"]).items(), key=lambda kv: (-kv[1], kv[0]))[:3])
            lines.append(f"| {c['env']} | {c['episodes']} | {percent(c['ceiling_rate'])} | "
                         f"{percent(c['any_success_rate'])} | {percent(c['mean_start_success'])} | "
                         f"{percent(c['repeatability'])} | {top or '-'} |")
        lines.append("")
    text = "\n".join(lines)
    tmp = out + ".tmp"
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except OSError as e:
        fail(f"{out}: cannot write ({e.strerror})")
    print(text, end="")


if __name__ == "__main__":
    main(sys.argv)
