#!/usr/bin/env python3
"""Where an agent process's CPU goes, per thread, while a swarm runs its rounds.

Launches a swarm of N agent processes through the discovery server (loopback UDP only, its own
DDS domain), waits until every agent is present, then takes each agent thread's CPU time and
context switches (/proc/PID/task/TID) over a window of rounds. Per agent it prints each thread's
cost per second and per round, and splits the round's cost in two: the busiest thread (the DDS
receive thread that runs the rounds) per message an agent sends or takes (2 + 2 x exports
heard: its perception, its decision, its exports out and in), and the other threads (timers,
heartbeats, discovery), whose cost comes per second, not per round. Run at two N, the split
tells a growth in N apart: more messages, dearer messages, or slower rounds.

Usage: bench/agent_threads.py [--build build] [--agents 200] [--rounds 300] [--seconds 5]
                              [--settle 8] [--domain 225] [--world "comm_range: 400"]
                              [--beside 175:256 | --beside swarm:175]
--world adds keys to the world section: a wider radio at a small N gives it the neighbourhoods of
a large one, so the two compare at the same messages per round.
--beside K:KB runs K more processes beside the swarm (bench_floor's agents and its coordinator: the
round's datagrams over loopback UDP, KB of their own memory walked per datagram; 0 for none);
--beside swarm:K a second firl swarm of K agents (the next DDS domain, its own server): the same
agents' cost with and without other processes' working sets in the machine's caches.
(FIRL_PROFILES and the other FIRL_ variables pass through to the swarm.)
"""
import argparse
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

HZ = os.sysconf("SC_CLK_TCK")


def children(pid):
    out = []
    try:
        for t in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{t}/children") as f:
                out += [int(x) for x in f.read().split()]
    except OSError:
        pass
    return out


def tree(root):
    todo, seen = [root], []
    while todo:
        p = todo.pop()
        seen.append(p)
        todo += children(p)
    return seen


def comm(pid):
    try:
        with open(f"/proc/{pid}/comm") as f:
            return f.read().strip()
    except OSError:
        return ""


def thread_sample(pid):
    """[(cpu ticks, voluntary switches, involuntary switches)] per thread of pid, in tid order."""
    rows = []
    for tid in sorted(int(t) for t in os.listdir(f"/proc/{pid}/task")):
        with open(f"/proc/{pid}/task/{tid}/stat") as f:
            stat = f.read()
        fields = stat[stat.rindex(")") + 2:].split()
        vol = invol = 0
        with open(f"/proc/{pid}/task/{tid}/status") as f:
            for line in f:
                if line.startswith("voluntary_ctxt_switches"):
                    vol = int(line.split()[1])
                elif line.startswith("nonvoluntary_ctxt_switches"):
                    invol = int(line.split()[1])
        rows.append((int(fields[11]) + int(fields[12]), vol, invol))
    return rows


def sample(agents):
    out = {}
    for p in agents:
        try:
            out[p] = thread_sample(p)
        except OSError:
            pass  # an agent that exited: left out of both ends of the window
    return out


def window(before, after, seconds):
    """Per thread slot, summed over the agents seen at both ends with the same threads:
    (ms of CPU, voluntary switches, involuntary switches) per agent and second."""
    slots, n = {}, 0
    for p, rb in after.items():
        ra = before.get(p)
        if ra is None or len(ra) != len(rb):
            continue
        n += 1
        for i, (x, y) in enumerate(zip(ra, rb)):
            s = slots.setdefault(i, [0, 0, 0])
            for k in range(3):
                s[k] += y[k] - x[k]
    if n == 0:
        raise SystemExit("agent_threads: no agent process lasted the whole window")
    return n, {i: (1000.0 * c / HZ / n / seconds, v / n / seconds, iv / n / seconds) for i, (c, v, iv) in slots.items()}


def lattice(n):
    """(rows, cols) of the swarm's lattice for n >= 1 agents: the most nearly square."""
    rows = int(n ** 0.5)
    while n % rows:
        rows -= 1
    return rows, n // rows


def participants_per_host(domain):
    """The participants of one host whose ports fit in `domain` (dds::participants_per_host)."""
    return max(0, (65535 - (7400 + 250 * domain + 11)) // 2 + 1)


def lines(path):
    try:
        with open(path) as f:
            return sum(1 for _ in f)
    except OSError:
        return 0


class Swarm:
    """A `firl launch` of n agent processes through its own discovery server on 127.0.0.1, random
    walk, in its own DDS domain; stop() ends it and kills by pid whatever it leaves behind."""

    def __init__(self, firl, out, name, n, rounds, world_keys, domain, dds_keys="", launch_keys=""):
        rows, _ = lattice(n)
        self.firl, self.domain = firl, domain
        self.run = os.path.join(out, "run" if name == "swarm" else f"run-{name}")
        self.yaml = os.path.join(out, f"{name}.yaml")
        self.log_path = os.path.join(out, f"launch-{name}.log" if name != "swarm" else "launch.log")
        self.n, self.launch, self.started = n, None, set()
        world = f", {world_keys}" if world_keys.strip() else ""
        dds = f", {dds_keys}" if dds_keys.strip() else ""
        launch = f", {launch_keys}" if launch_keys.strip() else ""
        with open(self.yaml, "w") as f:
            f.write(f"world: {{lattice_rows: {rows}, lattice_cols: {n // rows}{world}}}\n"
                    f"episode: {{rounds: {rounds}, episodes: 100000}}\n"
                    "agent: {policy: random, export_deadline_ms: 5000}\n"
                    "coordinator: {discovery_timeout_s: 120, decision_deadline_ms: 10000}\n"
                    f"dds: {{export_scope: radio, scope_by: auto, profile: discovery-server, "
                    f"server: \"127.0.0.1:{12000 + domain}\", interfaces: [127.0.0.1]{dds}}}\n"
                    f"launch: {{mode: eval, agents: processes, out: {self.run}, max_restarts: 0, "
                    f"discovery_server: true{launch}}}\n")

    def start(self):
        env = dict(os.environ, FIRL_DOMAIN=str(self.domain))
        with open(self.log_path, "w") as log:
            self.launch = subprocess.Popen([self.firl, "launch", self.yaml], env=env, stdout=log,
                                           stderr=subprocess.STDOUT)

    def wait_present(self):
        """Seconds until the coordinator saw every agent (its log), waiting at most 150 s."""
        coord_log = os.path.join(self.run, "logs", "coordinator.log")
        deadline = time.time() + 150
        while True:
            self.started.update(tree(self.launch.pid))
            if self.launch.poll() is not None:
                raise SystemExit(f"agent_threads: firl launch exited ({self.launch.returncode}); see {self.log_path}")
            if time.time() > deadline:
                raise SystemExit(f"agent_threads: the agents were not all present after 150 s; see {coord_log}")
            try:
                with open(coord_log) as f:
                    m = re.search(r"present after ([0-9.]+)", f.read())
                    if m:
                        return float(m.group(1))
            except OSError:
                pass
            time.sleep(0.5)

    def agents(self):
        procs = tree(self.launch.pid)
        self.started.update(procs)
        agents = [p for p in procs if comm(p).startswith("firl-agent")]
        if len(agents) != self.n:
            raise SystemExit(f"agent_threads: found {len(agents)} agent processes under the launch, not {self.n}")
        return agents

    def stop(self):
        if self.launch is None:
            return
        if self.launch.poll() is None:
            self.started.update(tree(self.launch.pid))
            self.launch.send_signal(signal.SIGINT)  # firl launch stops its processes
            try:
                self.launch.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.started.update(tree(self.launch.pid))
                self.launch.kill()
                self.launch.wait()
        for p in self.started - {self.launch.pid}:  # any left (the launch died, or was killed): by pid
            try:
                if comm(p).startswith(("firl", "fast-discovery", "callgrind", "valgrind")):
                    os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--agents", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=300, help="rounds per episode (episodes repeat)")
    ap.add_argument("--seconds", type=float, default=5.0, help="each window")
    ap.add_argument("--settle", type=float, default=8.0, help="wait after every agent is present")
    ap.add_argument("--domain", type=int, default=225)
    ap.add_argument("--world", default="", help='more world keys, e.g. "comm_range: 400"')
    ap.add_argument("--dds", default="", help='more dds keys, e.g. "export_slack: 64"')
    ap.add_argument("--beside", default="", metavar="K:KB|swarm:K",
                    help="K bench_floor processes beside the swarm, each walking KB per datagram; "
                         "or a second swarm of K agents")
    a = ap.parse_args()
    beside = None  # ("floor", K, KB) or ("swarm", K)
    if a.beside:
        m = re.fullmatch(r"(\d+):(\d+)", a.beside)
        w = re.fullmatch(r"swarm:(\d+)", a.beside)
        if m and 2 <= int(m.group(1)) <= 1000 and int(m.group(2)) <= 65536:
            beside = ("floor", int(m.group(1)), int(m.group(2)))
        elif w and 2 <= int(w.group(1)) <= 1000:
            beside = ("swarm", int(w.group(1)))
        else:
            raise SystemExit(f"agent_threads: --beside {a.beside}: K:KB (2 <= K <= 1000 bench_floor agents, "
                             f"KB <= 65536) or swarm:K (2 <= K <= 1000 agents)")
        if a.settle + a.seconds + 2 * 150 > 590:
            raise SystemExit("agent_threads: --beside: --settle + --seconds must leave the load running "
                             "through the window (at most 290 s together)")
    for bad, what in ((a.agents < 2, f"--agents {a.agents}: at least 2"), (a.rounds < 1, f"--rounds {a.rounds}: at least 1"),
                      (not (math.isfinite(a.seconds) and 0 < a.seconds <= 600), f"--seconds {a.seconds}: in (0, 600]"),
                      (not (math.isfinite(a.settle) and 0 <= a.settle <= 600), f"--settle {a.settle}: in [0, 600]"),
                      (not 0 <= a.domain <= 232, f"--domain {a.domain}: a DDS domain id in [0, 232]")):
        if bad:
            raise SystemExit(f"agent_threads: {what}")
    # Fast DDS listens on 7400 + 250 x domain + 11 + 2 x participant id: a high domain has ports for
    # too few participants on one host (dds/participant.hpp), which firl launch refuses; and past
    # 125 participants a domain's ports run into the next domain's, so the second swarm of --beside
    # swarm:K takes the first domain after the swarm's last port.
    beside_domain = a.domain + 1 + (a.agents + 1) // 125
    for d, n in ((a.domain, a.agents + 1),) + (((beside_domain, beside[1] + 1),) if beside and beside[0] == "swarm" else ()):
        fits = participants_per_host(d)
        if n > fits:
            raise SystemExit(f"agent_threads: domain {d} has ports for {fits} participants on one host, "
                             f"and the swarm makes {n}: use a lower --domain")
    firl = os.path.join(a.build, "bin", "firl")
    floor = os.path.join(a.build, "bin", "bench_floor")
    for exe in (firl,) + ((floor,) if beside and beside[0] == "floor" else ()):
        if not os.access(exe, os.X_OK):
            raise SystemExit(f"agent_threads: no {exe}: build first (scripts/build.sh)")

    out = tempfile.mkdtemp(prefix="firl-agent-threads.")
    swarm = Swarm(firl, out, "swarm", a.agents, a.rounds, a.world, a.domain, a.dds)
    run = swarm.run
    other = None  # the second swarm of --beside swarm:K
    load = None  # bench_floor of --beside K:KB
    try:
        if beside and beside[0] == "floor":
            load = subprocess.Popen([floor, "--agents", str(beside[1]), "--seconds", "600", "--repeats", "1",
                                     "--touch", str(beside[2])], stdout=subprocess.DEVNULL,
                                    stderr=subprocess.STDOUT)
            time.sleep(2)
            if load.poll() is not None:
                raise SystemExit(f"agent_threads: bench_floor exited ({load.returncode})")
        elif beside:
            other = Swarm(firl, out, "beside", beside[1], a.rounds, "", beside_domain)
            other.start()
            other.wait_present()
        swarm.start()
        present = swarm.wait_present()
        print(f"machine: {os.cpu_count()} cores; N = {a.agents} agents through the discovery server, "
              f"episodes of {a.rounds} rounds; all present after {present:.2f} s", file=sys.stderr)
        time.sleep(a.settle)
        agents = swarm.agents()
        steps = os.path.join(run, "steps.csv")
        # Each end's sample takes a while with hundreds of threads: the rounds are counted and
        # the clock read on the same side of it at both ends.
        r0, t0, s0 = lines(steps), time.time(), sample(agents)
        time.sleep(a.seconds)
        r1, t1, s1 = lines(steps), time.time(), sample(agents)
        if load is not None and load.poll() is not None:
            raise SystemExit(f"agent_threads: bench_floor ended ({load.returncode}) before the window did")
        if other is not None and other.launch.poll() is not None:
            raise SystemExit(f"agent_threads: the second swarm ended before the window did; see {other.log_path}")
    finally:
        if load is not None:  # its agents first, by pid, then itself
            kids = [p for p in tree(load.pid) if p != load.pid]
            for p in kids:
                try:
                    if comm(p) == "bench_floor":
                        os.kill(p, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            load.kill()
            load.wait()
            for _ in range(100):  # until they are gone (reaped), so that a next run starts clean
                if not any(os.path.exists(f"/proc/{p}") and comm(p) == "bench_floor" for p in kids):
                    break
                time.sleep(0.05)
        swarm.stop()
        if other is not None:
            other.stop()

    heard, scope_changes, scope_rounds = [], 0, 0
    for name in os.listdir(os.path.join(run, "logs")):
        if name.startswith("agent_"):
            with open(os.path.join(run, "logs", name)) as f:
                text = f.read()
            m = re.findall(r"exports heard ([0-9.]+)", text)
            if m:
                heard.append(float(m[-1]))
            c = re.findall(r"over (\d+) rounds \(scope \w+ by \w+, (\d+) changes", text)
            if c:
                scope_rounds, scope_changes = scope_rounds + int(c[-1][0]), scope_changes + int(c[-1][1])
    rounds = r1 - r0
    rate = rounds / (t1 - t0)
    n_run, run_w = window(s0, s1, t1 - t0)
    if rounds <= 0:
        raise SystemExit("agent_threads: no round ended in the running window")
    print(f"N = {n_run}: {rate:.1f} rounds/s in the running window ({rounds} rounds in {t1 - t0:.1f} s); "
          f"exports heard per agent and round, median over agents: "
          f"{statistics.median(heard) if heard else float('nan'):.2f}")
    if scope_rounds:
        print(f"export scope changes per agent and round, the whole run: {scope_changes / scope_rounds:.4f} "
              f"({scope_changes} over {scope_rounds} agent-rounds)")
    if beside and beside[0] == "floor":
        print(f"beside the swarm: {beside[1]} bench_floor agent processes (and their coordinator), "
              f"each walking {beside[2]} KB per datagram")
    elif beside:
        print(f"beside the swarm: a second swarm of {beside[1]} agent processes (the default lattice, "
              f"its own domain and discovery server)")
    fmt = "{:<8} {:>12} {:>14} {:>12} {:>14} {:>16}"
    print(fmt.format("thread", "ms/agent-s", "wakes/agent-s", "ms/round", "wakes/round", "preempted/agent-s"))
    tot = [0.0, 0.0]
    for i in sorted(run_w):
        ms, wakes, preempted = run_w[i]
        tot = [tot[0] + ms, tot[1] + wakes]
        if ms == 0 and wakes == 0:
            continue
        print(fmt.format(f"{i}{' main' if i == 0 else ''}", f"{ms:.3f}", f"{wakes:.2f}", f"{ms / rate:.4f}",
                         f"{wakes / rate:.3f}", f"{preempted:.2f}"))
    print(fmt.format("all", f"{tot[0]:.3f}", f"{tot[1]:.2f}", f"{tot[0] / rate:.4f}", f"{tot[1] / rate:.3f}", ""))
    busiest = max(run_w, key=lambda i: run_w[i][0])
    others = tot[0] - run_w[busiest][0]
    if heard:
        msgs = 2 + 2 * statistics.median(heard)
        print(f"per agent and round: {tot[0] / rate:.4f} ms = thread {busiest} {run_w[busiest][0] / rate:.4f} ms "
              f"({msgs:.1f} messages x {1000 * run_w[busiest][0] / rate / msgs:.2f} us) + the others "
              f"{others / rate:.4f} ms ({others:.3f} ms per agent-second over {rate:.1f} rounds/s)")
    print(f"(threads by creation order, 0 the main thread; wakes: voluntary context switches; logs in {out})")


if __name__ == "__main__":
    main()
