#!/usr/bin/env bash
# Every benchmark of firl in one command, one section each (see bench/README.md):
#   1. swarm: multi-process and in-process round rate, discovery, exports per agent, RSS (swarm_bench.sh)
#   2. the machine's floor under that round: N processes exchanging its datagrams over UDP on
#      127.0.0.1, no DDS (bench_floor; per agent and per datagram, as N grows)
#   3. where an agent's CPU goes, per thread, at the smallest and the largest N (agent_threads.py)
#   4. agent decision latency, Eigen vs libtorch (bench_policy, Google Benchmark medians of 5)
#   5. learner DQN updates/s beside the Python peers (run_learner_bench.sh)
#   6. weight-push latency to all agents of a 25-agent swarm (bench_weights)
#   7. with FIRL_BENCH_FULL=1: wall time of the paper's full training budget (100 episodes x 200
#      rounds, 25 agents), in-process and multi-process (firl train; about 5 and 15+ minutes)
# Usage: bench/run_all.sh [BUILD_DIR] [N ...]    (N for sections 1 and 2, default 25 50 100 200;
#                                                section 3 takes the first and the last, default 25 200)
# Build first with the benchmarks on (the default): scripts/build.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"; shift || true
BIN="$BUILD/bin"
for b in firl firl-agent firl-coordinator bench_weights bench_floor; do
  [[ -x "$BIN/$b" ]] || { echo "missing $BIN/$b: build first (scripts/build.sh)" >&2; exit 1; }
done
echo "== 1. swarm round rate =="
bench/swarm_bench.sh "$BUILD" "$@"
echo
echo "== 2. the machine's floor under the round (UDP on 127.0.0.1, no DDS) =="
floor_ns=$(IFS=,; echo "${*:-25,50,100,200}")
"$BIN/bench_floor" --agents "$floor_ns" || echo "bench_floor failed"
echo
echo "== 3. where an agent's CPU goes, per thread (through the discovery server) =="
if [[ $# -gt 0 ]]; then ns=("$@"); else ns=(25 200); fi
ends=("${ns[0]}"); [[ ${#ns[@]} -gt 1 ]] && ends+=("${ns[-1]}")
threads_log=$(mktemp /tmp/firl-bench-threads.XXXXXX)
for n in "${ends[@]}"; do
  bench/agent_threads.py --build "$BUILD" --agents "$n" --domain $(( 224 + $$ % 8 )) 2>>"$threads_log" ||
    echo "N = $n: agent_threads.py failed (see $threads_log)"
done
echo
echo "== 4. agent decision latency (8 neighbours, hidden 256) =="
if [[ -x "$BIN/bench_policy" ]]; then
  "$BIN/bench_policy" --benchmark_format=console 2>/dev/null | grep -E "median|Benchmark" || true
else
  echo "(bench_policy not built: needs libtorch)"
fi
echo
echo "== 5. learner updates/s (batch 32 graphs of 25 nodes, hidden 256) =="
if [[ -x "$BIN/bench_learner" ]]; then bench/run_learner_bench.sh "$BUILD" 2>/dev/null; else echo "(bench_learner not built)"; fi
echo
echo "== 6. weight push latency =="
FIRL_DOMAIN=$(( 220 + $$ % 10 )) "$BIN/bench_weights" --agents 25 --pushes 20
echo
echo "== 7. full training budget (100 episodes x 200 rounds) =="
if [[ "${FIRL_BENCH_FULL:-0}" == 1 ]]; then
  out=$(mktemp -d /tmp/firl-bench-full.XXXXXX)
  for agents in inproc processes; do
    start=$(date +%s.%N)
    FIRL_DOMAIN=$(( 223 + $$ % 10 )) "$BIN/firl" train --mode "$agents" --out "$out/$agents" \
      > "$out/$agents.log" 2>&1 || { echo "$agents: failed (see $out/$agents.log)"; continue; }
    awk -v s="$start" -v e="$(date +%s.%N)" -v a="$agents" 'BEGIN {printf "%-10s %8.1f s\n", a, e - s}'
  done
else
  echo "(skipped: set FIRL_BENCH_FULL=1 to run it)"
fi
