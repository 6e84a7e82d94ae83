#!/usr/bin/python3
"""Writes the results document (docs/results.md) from what the table scripts wrote into OUT.

    experiments/scripts/results_doc.py OUT [DOC=docs/results.md]

Reads OUT/table1.csv, table2.csv, table3.csv (whichever exist), the figures in OUT/figures/ (copied next to
DOC, into images/results/) and the run summaries (OUT/data, models, evals: their "seconds" give the cost).
Every number in DOC comes from those files; the prose around them is fixed here. Rerun it after the tables
change; never edit DOC by hand.
"""
import csv
import json
import pathlib
import shutil
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import tables  # noqa: E402  (the same labels, rows and paper numbers as the table scripts)

INTRO = """# Results

The paper's experiments as wts regenerates them: Tables 1-3 of Vosylius and Johns (CoRL 2022) with our
numbers and the paper's side by side, and the appendix's curves. This page is written by
`experiments/scripts/results_doc.py OUT` from the CSVs and run summaries the table scripts left in OUT;
every number below is in those files. Measurements behind the design choices (how repeatable the skills
are, what an oracle choice of start reaches, the variants of Ours's start choice, the solver comparison)
are in docs/measurements.md.

Cells are success % over evaluation episodes, mean ± sample std over seeds (a seed is one repetition: its
datasets, its models and its evaluation scenes), with the paper's mean after the slash. "-": not run, or a
method wts does not have yet (the rows BC and BC2 are end-to-end behaviour-cloned baselines, not built yet;
every row here runs the scripted skills, docs/skills.md)."""

PROSE = {
    "table1": """**Protocol** (paper, Section 5.1): every learned method is trained on the datasets of one env type and
evaluated on new scenes of that type. The paper compares Ours with end-to-end behaviour-cloned policies
(BC (eef), BC (joint)) trained in clutter; wts does not have them yet.""",
    "table2": """**Protocol** (paper, Section 5.2): leave one env type out. For env type k, every learned method is trained
on the datasets of the other env types and evaluated on scenes of type k ("to better showcase the
generalisation across unseen clutter"); the test `Experiments.TableScriptsRunAtTinyScale` checks, by the
dataset fingerprints in each model's header, that no model evaluated on k saw data of k. Rows: Naive (a
random collision-free viewing configuration, no learning), Generative (a CVAE that samples joint angles
from the segmented cloud, docs/network.md), Ours (paper) (the method exactly as the paper states it: 3
drawn starts, Ipopt without a trust region, no ranking, no fallback, the plain GATv2 network, Adam at 1e-4)
and Ours (the project's recipe, "Ours and the paper's method" below). docs/measurements.md section 3
measures where Ours falls short of the paper and why: the grasp skill's outcome does not repeat in clutter,
and in the shelves of env 5 the models rank the starts of one scene worse than chance (section 3.4).""",
    "table3": """**Protocol**: as Table 2. Rows: the paper's ablations of the affordance model's input representation,
each trained like Ours and used through the same start optimisation: PointNet (joint) (a global PointNet++
feature of the clouds concatenated with q; its gradient is taken with respect to q directly), PointNet
(Cartesian) (with the robot's key points instead of q), Ours (eef only) (the graph with only the gripper's
key points as robot nodes), and Ours. The paper's Table 3 has no full-model row; its Ours is Table 2's.

Why the paper's order (graph > eef only > PointNet) need not appear here: every row chooses among the same
drawn viewing starts (the 3 best-scoring of 16 optimised within a 0.2 rad trust region, the best drawn start
when no optimum is usable), so a representation changes the outcome only through how it ranks starts the
sampler already made feasible. The paper optimises 3 drawn starts without bound, so a model that extrapolates
badly moves its starts far into failure; here a weak model can do little worse than a random drawn start.
Where the grasp skill's outcome does not repeat (docs/measurements.md section 3.1), no ranking can be far
ahead of another.""",
}

DIFFERENCES = """## Ours and the paper's method

"Ours (paper)" is the method as the paper states it; "Ours" is the project's recipe. What differs, and why
(each measured in docs/measurements.md):

| | the paper | Ours in wts | why |
|---|---|---|---|
| starts optimised | 3 drawn viewing configurations | the 3 best-scoring of 16 drawn | the model ranks drawn starts well; the ranking alone is most of the gain |
| trust region | none | each joint within 0.2 rad of its start | far from the viewing sampler's configurations the model's gradient extrapolates (docs/optimize.md "Trust region") |
| no usable optimum | the episode fails | the best drawn start itself | a drawn start is free and sees the target by construction |
| network | GATv2 (PyG's) | GATv2 whose messages also carry the relative position | data efficiency in the shelves (docs/network.md "Position messages") |
| Adam | 1e-4 | 1e-3 | 1e-4 does not fit in the epochs the tables train for (docs/learning.md) |
| network preset | paper (2.4 M parameters) | small (0.6 M); Ours (paper) uses the paper preset at SCALE=paper only | a paper-preset training costs 4.5 times a small one |

Shared by both rows (not in the paper's text, needed by any implementation): positions in decimetres at the
network's input (docs/network.md "Input unit"), self-clearance rows in the start problem, and the walk back
of a run whose optimum fails the perceived-world check toward its start (docs/optimize.md)."""


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def fmt(v):
    return f"{float(v):.1f}"


def table_markdown(table, rows, skills, envs):
    methods = tables.TABLES[table][1]
    head = "| Method | " + " | ".join(f"Env {e} {s}" for e in envs for s in skills) + " |"
    lines = [head, "|---" * (1 + len(envs) * len(skills)) + "|"]
    for m in methods:
        cells = []
        for e in envs:
            for s in skills:
                r = next((x for x in rows if x["method"] == m and x["skill"] == s and x["env"] == str(e)), None)
                ours = f"{fmt(r['mean'])} ± {fmt(r['std'])}" if r and r["mean"] else "-"
                paper = fmt(r["paper_mean"]) if r and r["paper_mean"] else "-"
                cells.append(f"{ours} / {paper}")
        lines.append(f"| {tables.LABELS[m]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def findings(table, rows, skills, envs):
    """Generated statements: who is ahead of whom by more than the spread, per env type."""
    def cell(m, s, e):
        r = next((x for x in rows if x["method"] == m and x["skill"] == s and x["env"] == str(e)), None)
        return (float(r["mean"]), float(r["std"])) if r and r["mean"] else None

    out = []
    pairs = {"table1": [], "table2": [("ours", "naive"), ("ours", "generative"), ("ours", "ours-paper")],
             "table3": [("ours", "ours-eef"), ("ours-eef", "pointnet-joint"), ("ours-eef", "pointnet-cartesian")]}
    for a, b in pairs[table]:
        ahead, total, gaps = 0, 0, []
        for s in skills:
            for e in envs:
                ca, cb = cell(a, s, e), cell(b, s, e)
                if ca and cb:
                    total += 1
                    gap = ca[0] - cb[0]
                    gaps.append(gap)
                    if gap > max(ca[1], cb[1]):
                        ahead += 1
        if total:
            out.append(f"- {tables.LABELS[a]} is ahead of {tables.LABELS[b]} by more than the larger std in {ahead} "
                       f"of {total} cells (difference {min(gaps):+.1f} to {max(gaps):+.1f} points).")
    for m in tables.TABLES[table][1]:
        diffs = []
        for s in skills:
            for e in envs:
                r = next((x for x in rows if x["method"] == m and x["skill"] == s and x["env"] == str(e)), None)
                if r and r["mean"] and r["paper_mean"]:
                    diffs.append(float(r["mean"]) - float(r["paper_mean"]))
        if diffs:
            out.append(f"- {tables.LABELS[m]} against the paper: {min(diffs):+.1f} to {max(diffs):+.1f} points "
                       f"(mean {statistics.mean(diffs):+.1f}) over {len(diffs)} cells.")
    return "\n".join(out)


# Training the paper's network preset costs this many times the small preset's, a scene an epoch (docs/cluster.md
# "Measured here": 0.105 s against 0.023 s on one thread); the paper-scale estimate applies it to Ours (paper).
PAPER_PRESET_FACTOR = 4.5


def cost(out):
    """Run seconds from the summaries in OUT, by table, and the per-unit medians behind a paper-scale estimate.

    A file belongs to a table when its method (evals) or training recipe (models) is one of the table's rows
    and its protocol tag (env: per env type, not: leave one out) is the table's; datasets serve every table.
    Per-unit times count only the work a run did itself (a resumed run's earlier scenes or episodes are not
    in its seconds)."""
    units = {"scene": [], "epoch": {}, "episode": {}, "train_fraction": []}
    datasets = 0.0
    for s in (out / "data").glob("*.summary.json"):
        j = json.loads(s.read_text())
        datasets += j.get("seconds", 0.0)
        done = j.get("scenes", 0) - j.get("resumed_scenes", 0)
        if done > 0 and j.get("seconds"):
            units["scene"].append(j["seconds"] / done)
    runs = []  # (kind, name, tag, seconds)
    for s in (out / "models").glob("*.summary.json"):
        j = json.loads(s.read_text())
        recipe, tag = tables.parse_model_name(s.name)
        runs.append(("train", recipe, tag, j.get("train_seconds", 0.0)))
        if j.get("train_scenes") and j.get("epochs") and j.get("train_seconds"):
            units["epoch"].setdefault(recipe, []).append(j["train_seconds"] / (j["train_scenes"] * j["epochs"]))
            units["train_fraction"].append(j["train_scenes"] / j["scenes"])
    for s in (out / "evals").glob("*.jsonl.summary.json"):
        j = json.loads(s.read_text())
        method, tag = tables.parse_eval_name(s.name)
        runs.append(("eval", method, tag, j.get("seconds", 0.0)))
        done = j.get("episodes", 0) - j.get("resumed_episodes", 0)
        if done > 0 and j.get("seconds"):
            units["episode"].setdefault(method, []).append(j["seconds"] / done)
    by_table = {}
    for table, (protocol, methods) in tables.TABLES.items():
        tag = tables.protocol_tag(protocol)
        recipes = {tables.METHODS[m][0] for m in methods if m in tables.METHODS and tables.METHODS[m][0]}
        train = sum(sec for kind, name, t, sec in runs if kind == "train" and t == tag and name in recipes)
        ev = sum(sec for kind, name, t, sec in runs if kind == "eval" and t == tag and name in methods)
        if train or ev:
            by_table[table] = (train, ev)
    return datasets, by_table, units


def paper_estimate(units):
    """Run hours at SCALE=paper from the per-unit medians: (datasets, {table: (train, eval)}), or None."""
    p = tables.SCALES["paper"]
    cells = 2 * len(tables.ALL_ENVS) * len(p["seeds"])  # skills x env types x seeds: datasets, trainings, cells
    if not units["scene"]:
        return None
    datasets = cells * p["scenes"] * statistics.median(units["scene"])
    train_fraction = statistics.median(units["train_fraction"]) if units["train_fraction"] else 1.0
    out = {}
    for table, (protocol, methods) in tables.TABLES.items():
        envs_trained = 1 if protocol == "per-env" else len(tables.ALL_ENVS) - 1
        train = ev = 0.0
        complete = True
        for m in methods:
            if m in tables.NOT_BUILT:
                continue
            recipe = tables.METHODS[m][0]
            if recipe:
                if recipe not in units["epoch"]:
                    complete = False
                    continue
                factor = PAPER_PRESET_FACTOR if recipe == "graph-paper" and p["paper_preset"] == "paper" else 1.0
                scenes = envs_trained * p["scenes"] * train_fraction  # the rest are validation scenes
                train += cells * scenes * p["epochs"] * statistics.median(units["epoch"][recipe]) * factor
            if m not in units["episode"]:
                complete = False
                continue
            ev += cells * p["episodes"] * statistics.median(units["episode"][m])
        if complete:
            out[table] = (train, ev)
    return datasets, out


def cost_section(out):
    datasets, by_table, units = cost(out)

    def hours(sec):
        return f"{sec / 3600:.1f}"

    lines = ["## Cost on this machine", "",
             "Run hours: the sum of each run's own seconds in the summaries in OUT (collect and eval: the whole"
             " command; train: the training loop). The datasets serve every table and count once; a row in two"
             " tables (Ours) counts in each. Runs that shared the cores (trainings side by side) or were paused"
             " count their whole time, so a phase's wall-clock can be less than its run hours.", "",
             "| | collect | train | eval | total |", "|---|---|---|---|---|",
             f"| datasets (every table) | {hours(datasets)} | | | {hours(datasets)} |"]
    for table, (train, ev) in by_table.items():
        lines.append(f"| Table {table[-1]} | | {hours(train)} | {hours(ev)} | {hours(train + ev)} |")
    lines += ["", "Per unit, the median over runs:", ""]
    if units["scene"]:
        lines.append(f"- a training scene collected (its rollouts from every start): "
                     f"{statistics.median(units['scene']):.2f} s")
    for recipe, v in sorted(units["epoch"].items()):
        lines.append(f"- a training scene an epoch, training recipe {recipe}: {statistics.median(v):.3f} s")
    for m, v in sorted(units["episode"].items()):
        lines.append(f"- an evaluation episode, {tables.LABELS.get(m, m)}: {statistics.median(v):.2f} s")
    estimate = paper_estimate(units)
    if estimate:
        p = tables.SCALES["paper"]
        d, per_table = estimate
        lines += ["", f"`SCALE=paper` ({p['scenes']} scenes x {p['configs']} starts a dataset, {p['epochs']} epochs, "
                  f"{p['episodes']} episodes per cell and seed, {len(p['seeds'])} seeds) estimated from these medians"
                  f" (Ours (paper) trains the paper's network preset there: {PAPER_PRESET_FACTOR} times the small"
                  " preset's cost, docs/cluster.md \"Measured here\"), in run hours on this machine, for the rows wts has:", "",
                  "| | collect | train | eval | total |", "|---|---|---|---|---|",
                  f"| datasets (every table) | {hours(d)} | | | {hours(d)} |"]
        for table, (train, ev) in per_table.items():
            lines.append(f"| Table {table[-1]} | | {hours(train)} | {hours(ev)} | {hours(train + ev)} |")
        lines += ["", "docs/cluster.md says how a cluster splits them (`SHARD`, `LAUNCHER`, `TRAIN_JOBS`)."]
    return "\n".join(lines)


def main():
    if len(sys.argv) not in (2, 3):
        print("usage: results_doc.py OUT [DOC=docs/results.md]", file=sys.stderr)
        sys.exit(2)
    out = pathlib.Path(sys.argv[1])
    doc = pathlib.Path(sys.argv[2] if len(sys.argv) == 3 else "docs/results.md")
    parts = [INTRO]
    images = doc.parent / "images" / "results"
    found = False
    for table in tables.TABLES:
        path = out / f"{table}.csv"
        if not path.exists():
            continue
        rows = read_csv(path)
        measured = [r for r in rows if r["mean"]]
        if not measured:
            continue
        found = True
        skills = [s for s in ("grasp", "place") if any(r["skill"] == s for r in measured)]
        envs = sorted({int(r["env"]) for r in measured})
        scale = measured[0]["scale"]
        seeds = sorted({int(r["seeds"]) for r in measured})
        episodes = sorted({int(r["episodes"]) for r in measured})
        number = table[-1]
        parts.append(f"## Table {number}\n\n{PROSE[table]}\n\n"
                     f"    SCALE={scale} experiments/scripts/{table}.sh OUT\n\n"
                     f"{'/'.join(map(str, seeds))} seed{'' if seeds == [1] else 's'} per cell, "
                     f"{'/'.join(map(str, episodes))} evaluation episodes per cell in all (SCALE={scale}, "
                     f"experiments/scripts/tables.py says what it means; a std over one seed is 0).\n\n"
                     + table_markdown(table, rows, skills, envs) + "\n\n" + findings(table, rows, skills, envs))
        figs = []
        for skill in skills:
            src = out / "figures" / f"{table}_{skill}.png"
            if src.exists():
                images.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(src, images / src.name)
                figs.append(f"![{table}, {skill}](images/results/{src.name})")
        if figs:
            parts.append(" ".join(figs))
    if not found:
        print(f"results_doc.py: no table with results in {out}", file=sys.stderr)
        sys.exit(1)
    parts.append(cost_section(out))
    parts.append(DIFFERENCES)
    text = "\n\n".join(parts) + "\n"
    tmp = doc.with_name(doc.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(doc)
    print(doc)


if __name__ == "__main__":
    main()
