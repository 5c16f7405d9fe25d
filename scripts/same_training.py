#!/usr/bin/env python3
"""Compares two training runs' train_episodes.csv column by column (wall_s aside): prints how many
episodes agree exactly, and the first that differs. Exit 0 when all shared episodes agree and
both runs have the same number, 1 otherwise. Usage: same_training.py RUN_A RUN_B"""
import csv, os, sys

if len(sys.argv) != 3:
    sys.exit(__doc__)


def rows(run):
    path = os.path.join(run, "train_episodes.csv") if os.path.isdir(run) else run
    with open(path) as f:
        return list(csv.DictReader(f)), path


a, pa = rows(sys.argv[1])
b, pb = rows(sys.argv[2])
cols = [c for c in (a[0].keys() if a else []) if c != "wall_s"]
same = 0
for ra, rb in zip(a, b):
    diff = [c for c in cols if ra.get(c) != rb.get(c)]
    if diff:
        print(f"episode {ra.get('episode')}: differs in " +
              ", ".join(f"{c} ({ra.get(c)} against {rb.get(c)})" for c in diff))
        break
    same += 1
wall = lambda r: float(r[-1]["wall_s"]) if r and "wall_s" in r[-1] else float("nan")
print(f"{same} of {len(a)} / {len(b)} episodes identical in {', '.join(cols)} "
      f"({pa}: {wall(a):.0f} s, {pb}: {wall(b):.0f} s of training)")
sys.exit(0 if same == len(a) == len(b) else 1)
