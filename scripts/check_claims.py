#!/usr/bin/env python3
"""Checks the paper's claims (Aguzzi, Viroli, Esterle, ACSOS 2023, Section IV) against an
evaluation summary.json written by `firl eval`, claim by claim, and prints a Markdown report:
the claims, the evidence behind the ones that fail, the learned policies against the
field-following baseline, and (optional) the same policies evaluated with more agents.
Exit status 0 always: the report says which claims hold.
Usage: check_claims.py summary.json [--generalisation N=summary_N.json ...]"""
import json, math, os, re, sys

args = sys.argv[1:]
if not args or args[0].startswith("-"):
    sys.exit(__doc__)
s = json.load(open(args[0]))
general = {}
i = 1
while i < len(args):
    if args[i] != "--generalisation" or i + 1 >= len(args) or "=" not in args[i + 1]:
        sys.exit(f"check_claims.py: unexpected argument '{args[i]}'\n{__doc__}")
    n, path = args[i + 1].split("=", 1)
    general[int(n)] = json.load(open(path))
    i += 2

scen = ["zone-fixed", "two-zones", "moving"]
methods = ["FIRL", "GNN", "MLP"]


def get(sc, m, key, zone=None, src=None):
    e = (src or s).get(sc, {}).get(m)
    if e is None:
        return None
    if zone is not None:
        return e["zones"][zone][key]["mean"] if "zones" in e and len(e["zones"]) > zone else None
    return e[key]["mean"] if key in e else None


lines = ["# Does this implementation reproduce the paper?", "",
         "Each claim of the paper, with the numbers measured here (means over seeds and runs).", "",
         "| # | claim | measured | holds |", "|---|---|---|---|"]
failed = []
n = 0


def claim(text, measured, ok, tag=None):
    global n
    n += 1
    lines.append(f"| {n} | {text} | {measured} | {'yes' if ok else ('n/a' if ok is None else '**no**')} |")
    if ok is False and tag:
        failed.append((n, tag))


for sc in scen:
    for key, name in (("coverage_final", "final"), ("coverage_mean", "time-averaged")):
        f, g, m = (get(sc, x, key) for x in methods)
        if None in (f, g, m):
            claim(f"FIRL covers more than GNN and MLP on {sc} ({name})", "missing", None)
            continue
        claim(f"FIRL covers more than GNN-without-field and MLP on {sc} ({name} coverage)",
              f"FIRL {f:.3f}, GNN {g:.3f}, MLP {m:.3f}", f > g and f > m)
f, g, m = (get("moving", x, "inside_mean") for x in methods)
if None not in (f, g, m):
    claim("FIRL has the most agents inside on Moving (time-averaged)", f"FIRL {f:.1f}, GNN {g:.1f}, MLP {m:.1f}",
          f > g and f > m)
z0, z1 = get("two-zones", "FIRL", "coverage_final", 0), get("two-zones", "FIRL", "coverage_final", 1)
if None not in (z0, z1):
    claim("FIRL splits the swarm in balance on Two Zones (zone coverages within 5 percentage points)",
          f"zone 0 {z0:.3f}, zone 1 {z1:.3f}, difference {abs(z0 - z1):.3f}", abs(z0 - z1) <= 0.05, "balance")
m_fix, f_fix = get("zone-fixed", "MLP", "coverage_mean"), get("zone-fixed", "FIRL", "coverage_mean")
if None not in (m_fix, f_fix):
    claim("the MLP fails to generalise (on Zone Fixed it covers less than half of what FIRL covers)",
          f"MLP {m_fix:.3f}, FIRL {f_fix:.3f}", m_fix < 0.5 * f_fix, "mlp")

# For information: the order of the two baselines.
order = []
for sc in scen:
    g, m = get(sc, "GNN", "coverage_mean"), get(sc, "MLP", "coverage_mean")
    if None not in (g, m):
        order.append(f"{sc}: {'MLP' if m > g else 'GNN-without-field'} ahead (MLP {m:.3f}, GNN {g:.3f})")
if order:
    lines += ["", "For information, GNN-without-field against MLP (time-averaged coverage): " + "; ".join(order) + "."]


def two_zone_geometry():
    """Start-lattice agents nearer each Two Zones centre (case study lattice of DESIGN.md)."""
    here = os.path.dirname(os.path.abspath(__file__))
    text = open(os.path.join(here, "..", "launch", "scenarios", "two-zones.yaml")).read()
    centres = [(float(a), float(b)) for a, b in re.findall(r"center:\s*\[\s*([-\d.]+)\s*,\s*([-\d.]+)\s*\]", text)]
    near = [0] * len(centres)
    for r in range(5):
        for c in range(5):
            p = (100 + 200 * c, 100 + 200 * r)
            near[min(range(len(centres)), key=lambda k: math.dist(p, centres[k]))] += 1
    return centres, near


for num, tag in failed:
    lines += [""]
    if tag == "balance":
        centres, near = two_zone_geometry()
        e = s["two-zones"]
        ins = {m: [e[m]["zones"][k]["inside_final"]["mean"] for k in range(2)] for m in e if "zones" in e[m]}
        lines += [f"**Why claim {num} fails.** The swarm splits as its start positions do, not in halves. Of the 25 "
                  f"start lattice points, {near[0]} are nearer zone 0 {centres[0]} and {near[1]} nearer zone 1 "
                  f"{centres[1]}. The gradient-cast field points each agent to its nearest source, and FIRL, like "
                  f"the field-following policy, ends with about that split of agents inside (final, zone 0 : "
                  f"zone 1): " +
                  ", ".join(f"{m} {a:.1f} : {b:.1f}" for m, (a, b) in ins.items()) + ". "
                  f"Equal zones covered by {near[0]} and {near[1]} agents cannot be covered within 5 points; "
                  "the hand-designed field-following policy is as unbalanced "
                  f"({get('two-zones', 'field-following', 'coverage_final', 0):.3f} / "
                  f"{get('two-zones', 'field-following', 'coverage_final', 1):.3f}). "
                  "A balanced split would need agents to leave the nearer zone, which nothing in a 1-hop "
                  "field of distances tells them. This is a property of the method on this scenario "
                  "(DESIGN.md's lattice and zone centres), not a defect found in the implementation."]
    if tag == "mlp":
        fi, mi = get("zone-fixed", "FIRL", "inside_mean"), get("zone-fixed", "MLP", "inside_mean")
        fc, mc = get("zone-fixed", "FIRL", "coverage_mean"), get("zone-fixed", "MLP", "coverage_mean")
        lines += [f"**Why claim {num} fails.** The MLP reads the FIRL features of its agent alone (field "
                  "direction θ/R and ζ, DESIGN.md), so it does not need to know where the phenomenon is: it "
                  f"learns to follow the field, and almost as many of its agents get inside as FIRL's "
                  f"({mi:.1f} against {fi:.1f} on Zone Fixed, time-averaged). What it cannot do without "
                  "neighbours is spread out: its agents crowd, so each agent inside covers less "
                  f"(coverage per agent inside {mc / mi:.4f} against FIRL's {fc / fi:.4f}). The MLP therefore "
                  "generalises worse than FIRL but does not fail outright; the features, not a bug, make "
                  "the difference with the paper's account."]

# Every learned policy against the hand-designed field-following one.
ff = {sc: get(sc, "field-following", "coverage_mean") for sc in scen}
if all(v is not None for v in ff.values()):
    lines += ["", "## Learned policies against field-following", "",
              "Time-averaged coverage, as a share of the field-following policy's:", "",
              "| scenario | field-following | " + " | ".join(methods) + " |",
              "|---|---|" + "---|" * len(methods)]
    better = []
    for sc in scen:
        row = [f"{sc}", f"{ff[sc]:.3f}"]
        for m in methods:
            v = get(sc, m, "coverage_mean")
            row.append("–" if v is None else f"{v:.3f} ({100 * v / ff[sc]:.0f} %)")
            if v is not None and v > ff[sc]:
                better.append(f"{m} on {sc}")
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", ("Learned policies better than field-following: " + ", ".join(better) + ".") if better else
              "Plainly: no learned policy covers as much as the field-following baseline on any scenario at "
              "this training budget; FIRL comes closest."]

if general:
    sizes = [25] + sorted(general)
    srcs = {25: s, **general}
    lines += ["", "## Generalisation: trained with 25 agents, evaluated with more", "",
              "Same policies; the lattice keeps its 200 m spacing and the phenomena are placed on the "
              "proportionally larger area (`firl eval --agents N`). Time-averaged coverage, and in brackets "
              "the time-averaged share of agents inside.", "",
              "| method | scenario | " + " | ".join(f"{k} agents" for k in sizes) + " |",
              "|---|---|" + "---|" * len(sizes)]
    for m in methods + ["field-following"]:
        for sc in scen:
            row = [m, sc]
            for k in sizes:
                c, ins = get(sc, m, "coverage_mean", src=srcs[k]), get(sc, m, "inside_mean", src=srcs[k])
                row.append("–" if c is None else f"{c:.3f} ({100 * ins / k:.0f} %)")
            lines.append("| " + " | ".join(row) + " |")
print("\n".join(lines))
