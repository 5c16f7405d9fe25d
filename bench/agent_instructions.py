#!/usr/bin/env python3
"""How many instructions one agent process executes per round in a running swarm, per thread.

`agent_threads.py` measures an agent's CPU time, which on a shared machine grows with the number
of processes whose memory passes through the same caches between two of its turns. This counts
its work instead: one agent of the swarm starts under valgrind's callgrind (`launch.agent_prefix`,
only that agent; instrumentation off until the swarm has settled), which counts the instructions
each of its threads executes over a window of rounds, whatever else the machine does. The swarm
is the one agent_threads.py runs (the lattice, a random walk, through a discovery server on
127.0.0.1, its own DDS domain). Under callgrind the agent runs ~50 times slower; at small N it
paces the swarm's rounds, which changes how its fixed per-second work (timers, discovery) spreads
over rounds, not what a round costs it.

  bench/agent_instructions.py --build build --agents 200          # the agent nearest the centre
  bench/agent_instructions.py --build build --agents 25 --agent 2 --world "comm_range: 400"
"""
import argparse
import glob
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from agent_threads import Swarm, lattice, lines, participants_per_host, tree  # noqa: E402


def cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().rstrip(b"\0").split(b"\0")
    except OSError:
        return []


def control(pid, *args):
    """callgrind_control on the traced agent; its output only when it fails."""
    r = subprocess.run(["callgrind_control", *args, pid], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"agent_instructions: callgrind_control {' '.join(args)} {pid} failed: "
                         f"{(r.stdout + r.stderr).strip()}")


def totals(pattern):
    """{thread number: instructions} from callgrind's per-thread dump files."""
    out = {}
    for path in glob.glob(pattern):
        m = re.search(r"-(\d+)$", path)
        if not m:
            continue
        with open(path) as f:
            for line in f:
                if line.startswith(("summary:", "totals:")):
                    out[int(m.group(1))] = int(line.split()[1])
                    break
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--agents", type=int, default=200)
    ap.add_argument("--agent", type=int, default=-1, help="which agent (default: the one nearest the lattice's centre)")
    ap.add_argument("--rounds", type=int, default=300, help="rounds per episode (episodes repeat)")
    ap.add_argument("--seconds", type=float, default=20.0, help="the counted window")
    ap.add_argument("--settle", type=float, default=10.0, help="wait after every agent is present")
    ap.add_argument("--domain", type=int, default=225)
    ap.add_argument("--world", default="", help='more world keys, e.g. "comm_range: 400"')
    a = ap.parse_args()
    for bad, what in ((a.agents < 2, f"--agents {a.agents}: at least 2"),
                      (a.agent >= a.agents, f"--agent {a.agent}: one of the swarm's 0-{a.agents - 1}"),
                      (a.rounds < 1, f"--rounds {a.rounds}: at least 1"),
                      (not (math.isfinite(a.seconds) and 0 < a.seconds <= 600), f"--seconds {a.seconds}: in (0, 600]"),
                      (not (math.isfinite(a.settle) and 0 <= a.settle <= 600), f"--settle {a.settle}: in [0, 600]"),
                      (not 0 <= a.domain <= 232, f"--domain {a.domain}: a DDS domain id in [0, 232]")):
        if bad:
            raise SystemExit(f"agent_instructions: {what}")
    fits = participants_per_host(a.domain)
    if a.agents + 1 > fits:
        raise SystemExit(f"agent_instructions: domain {a.domain} has ports for {fits} participants on one host, "
                         f"and the swarm makes {a.agents + 1}: use a lower --domain")
    firl = os.path.join(a.build, "bin", "firl")
    if not os.access(firl, os.X_OK):
        raise SystemExit(f"agent_instructions: no {firl}: build first (scripts/build.sh)")
    for tool in ("valgrind", "callgrind_control"):
        if not shutil.which(tool):
            raise SystemExit(f"agent_instructions: no {tool} on PATH (Debian package valgrind; "
                             f"scripts/install_deps.sh installs it)")

    out = tempfile.mkdtemp(prefix="firl-agent-instructions.")
    cg = os.path.join(out, "callgrind.out")
    rows, cols = lattice(a.agents)
    agent = a.agent if a.agent >= 0 else (rows // 2) * cols + cols // 2
    prefix = (f"agent_prefix: [valgrind, --tool=callgrind, --instr-atstart=no, --separate-threads=yes, "
              f"\"--callgrind-out-file={cg}\"], prefix_agents: [{agent}]")
    swarm = Swarm(firl, out, "swarm", a.agents, a.rounds, a.world, a.domain, launch_keys=prefix)
    try:
        swarm.start()
        present = swarm.wait_present()
        print(f"machine: {os.cpu_count()} cores; N = {a.agents} agents ({rows} x {cols} lattice) through the "
              f"discovery server; all present after {present:.2f} s", file=sys.stderr)
        time.sleep(a.settle)
        want = f"{agent}".encode()
        traced = [p for p in tree(swarm.launch.pid)
                  if b"--tool=callgrind" in cmdline(p) and cmdline(p)[-2:] == [b"--id", want]]
        if len(traced) != 1:
            raise SystemExit(f"agent_instructions: agent {agent} under callgrind not found among the launch's processes")
        pid = str(traced[0])
        steps = os.path.join(swarm.run, "steps.csv")
        control(pid, "-i", "on")
        r0, t0 = lines(steps), time.time()
        time.sleep(a.seconds)
        control(pid, "-d", "window")
        r1, t1 = lines(steps), time.time()
        control(pid, "-i", "off")
    finally:
        swarm.stop()
    rounds = r1 - r0
    if rounds <= 0:
        raise SystemExit("agent_instructions: no round ended in the counted window")
    per_thread = totals(f"{cg}.1-*")
    if not per_thread or sum(per_thread.values()) == 0:
        raise SystemExit(f"agent_instructions: callgrind wrote no counts (see {swarm.run}/logs/agent_{agent}.log)")
    heard = float("nan")
    with open(os.path.join(swarm.run, "logs", f"agent_{agent}.log")) as f:
        m = re.findall(r"exports heard ([0-9.]+)", f.read())
        if m:
            heard = float(m[-1])
    if math.isnan(heard):
        print(f"(agent {agent} left no exports-heard line: its exit was cut short; the per-message figure "
              f"is unknown)")
    print(f"N = {a.agents}: agent {agent} under callgrind for {t1 - t0:.1f} s: {rounds} rounds "
          f"({rounds / (t1 - t0):.1f} rounds/s); it heard {heard:.2f} exports a round")
    fmt = "{:<8} {:>16} {:>14}"
    print(fmt.format("thread", "instructions", "per round"))
    for i in sorted(per_thread):
        if per_thread[i]:
            print(fmt.format(f"{i}{' main' if i == 1 else ''}", per_thread[i], f"{per_thread[i] / rounds / 1000:.1f} K"))
    total = sum(per_thread.values())
    busiest = max(per_thread, key=per_thread.get)
    msgs = 2 + 2 * heard
    print(fmt.format("all", total, f"{total / rounds / 1000:.1f} K"))
    print(f"instructions per agent and round: {total / rounds / 1000:.1f} K = thread {busiest} "
          f"{per_thread[busiest] / rounds / 1000:.1f} K ({msgs:.1f} messages x {per_thread[busiest] / rounds / msgs / 1000:.2f} K) "
          f"+ the others {(total - per_thread[busiest]) / rounds / 1000:.1f} K")
    print(f"(threads numbered by callgrind, 1 the main thread; files in {out})")


if __name__ == "__main__":
    main()
