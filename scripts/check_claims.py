#!/usr/bin/env python3
"""Checks the paper's claims (Aguzzi, Viroli, Esterle, ACSOS 2023, Section IV) against an
evaluation summary.json written by `firl eval`, claim by claim, and prints a Markdown report.
Exit status 0 always: the report says which claims hold. Usage: check_claims.py summary.json"""
import json, sys

s = json.load(open(sys.argv[1]))
scen = ["zone-fixed", "two-zones", "moving"]
def get(sc, m, key, zone=None):
    e = s.get(sc, {}).get(m)
    if e is None:
        return None
    if zone is not None:
        return e["zones"][zone][key]["mean"]
    return e[key]["mean"]
lines = ["# Does this implementation reproduce the paper?", "",
         "Each claim of the paper, with the numbers measured here (means over seeds and runs).", "",
         "| # | claim | measured | holds |", "|---|---|---|---|"]
n = 0
def claim(text, measured, ok):
    global n
    n += 1
    lines.append(f"| {n} | {text} | {measured} | {'yes' if ok else ('n/a' if ok is None else '**no**')} |")
for sc in scen:
    for key, name in (("coverage_final", "final"), ("coverage_mean", "time-averaged")):
        f, g, m = get(sc, "FIRL", key), get(sc, "GNN", key), get(sc, "MLP", key)
        if None in (f, g, m):
            claim(f"FIRL covers more than GNN and MLP on {sc} ({name})", "missing", None)
            continue
        claim(f"FIRL covers more than GNN-without-field and MLP on {sc} ({name} coverage)",
              f"FIRL {f:.3f}, GNN {g:.3f}, MLP {m:.3f}", f > g and f > m)
f, g, m = (get("moving", x, "inside_mean") for x in ("FIRL", "GNN", "MLP"))
if None not in (f, g, m):
    claim("FIRL has the most agents inside on Moving (time-averaged)", f"FIRL {f:.1f}, GNN {g:.1f}, MLP {m:.1f}", f > g and f > m)
e = s.get("two-zones", {}).get("FIRL")
if e and "zones" in e and len(e["zones"]) >= 2:
    z0, z1 = e["zones"][0]["coverage_final"]["mean"], e["zones"][1]["coverage_final"]["mean"]
    claim("FIRL splits the swarm in balance on Two Zones (zone coverages within 5 percentage points)",
          f"zone 0 {z0:.3f}, zone 1 {z1:.3f}, difference {abs(z0 - z1):.3f}", abs(z0 - z1) <= 0.05)
m_fix, m_mov = get("zone-fixed", "MLP", "coverage_mean"), get("moving", "MLP", "coverage_mean")
f_fix = get("zone-fixed", "FIRL", "coverage_mean")
if None not in (m_fix, f_fix):
    claim("the MLP fails to generalise (on Zone Fixed it covers less than half of what FIRL covers)",
          f"MLP {m_fix:.3f}, FIRL {f_fix:.3f}", m_fix < 0.5 * f_fix)
ff = {sc: get(sc, "field-following", "coverage_mean") for sc in scen}
if all(v is not None for v in ff.values()):
    lines += ["", "For reference, the hand-designed field-following policy (time-averaged coverage): " +
              ", ".join(f"{sc} {v:.3f}" for sc, v in ff.items()) + "."]
print("\n".join(lines))
