#!/usr/bin/env python3
"""Training curves over seeds (the paper's Figure 4): reads RUN/train_episodes.csv of every
training run folder named train-<method>-seed<s>, writes OUT/training_<method>.csv (episode, mean
and min/max over seeds of coverage and reward), OUT/training.md, and gnuplot plots in OUT/plots/.
Usage: training_curves.py OUT RUN_DIR..."""
import csv, os, re, subprocess, sys
from collections import defaultdict

out, dirs = sys.argv[1], sys.argv[2:]
runs = defaultdict(list)  # method -> list of {episode: (coverage, reward)}
for d in dirs:
    m = re.search(r"train-(\w+)-seed(\d+)", os.path.basename(d.rstrip("/")))
    path = os.path.join(d, "train_episodes.csv")
    if not m or not os.path.exists(path):
        continue
    with open(path) as f:
        rows = {int(r["episode"]): (float(r["coverage"]), float(r["reward"])) for r in csv.DictReader(f)}
    runs[m.group(1)].append(rows)
os.makedirs(os.path.join(out, "plots"), exist_ok=True)
md = ["# Training curves (mean over seeds; min-max band)", "",
      "| method | seeds | coverage, first 10 episodes | coverage, last 10 episodes | reward, last 10 episodes |",
      "|---|---|---|---|---|"]
files = {}
for method, seeds in sorted(runs.items()):
    episodes = sorted(set.intersection(*[set(s) for s in seeds]))
    path = os.path.join(out, f"training_{method}.csv")
    files[method] = path
    with open(path, "w") as f:
        f.write("episode,coverage_mean,coverage_min,coverage_max,reward_mean,reward_min,reward_max\n")
        for e in episodes:
            c = [s[e][0] for s in seeds]
            r = [s[e][1] for s in seeds]
            f.write(f"{e},{sum(c)/len(c)},{min(c)},{max(c)},{sum(r)/len(r)},{min(r)},{max(r)}\n")
    def avg(sel, k):
        v = [s[e][k] for s in seeds for e in sel]
        return sum(v) / len(v) if v else float("nan")
    md.append(f"| {method.upper()} | {len(seeds)} | {avg(episodes[:10], 0):.3f} | {avg(episodes[-10:], 0):.3f} | {avg(episodes[-10:], 1):.3f} |")
with open(os.path.join(out, "training.md"), "w") as f:
    f.write("\n".join(md) + "\n")
colours = ["#1f77b4", "#d62728", "#2ca02c"]
for what, col in (("coverage", 2), ("reward", 5)):
    script = os.path.join(out, "plots", f"training_{what}.gp")
    parts = []
    for i, (method, path) in enumerate(sorted(files.items())):
        c = colours[i % 3]
        parts.append(f"'{path}' skip 1 using 1:{col+1}:{col+2} with filledcurves fs transparent solid 0.15 noborder lc rgb '{c}' notitle")
        parts.append(f"'{path}' skip 1 using 1:{col} with lines lw 2 lc rgb '{c}' title '{method.upper()}'")
    with open(script, "w") as f:
        f.write("set datafile separator ','\nset grid\nset key bottom right\n"
                f"set title 'Training: {what} per episode (mean over seeds, min-max band)'\n"
                f"set xlabel 'episode'\nset ylabel '{what}'\n"
                f"set terminal pngcairo size 1000,560\nset output '{out}/plots/training_{what}.png'\nplot " + ", ".join(parts) + "\n"
                f"set terminal svg size 1000,560\nset output '{out}/plots/training_{what}.svg'\nreplot\n")
    subprocess.run(["gnuplot", script], check=False)
print("\n".join(md))
