#!/usr/bin/env bash
# Every benchmark of firl in one command, one section each (see bench/README.md):
#   1. swarm: multi-process and in-process round rate, discovery, exports per agent, RSS (swarm_bench.sh),
#      with both discovery profiles (simple and the discovery server) unless FIRL_BENCH_PROFILE says
#   2. the machine's floor under that round: N processes exchanging its datagrams over UDP on
#      127.0.0.1, no DDS (bench_floor; per agent and per datagram, as N grows)
#   3. where an agent's CPU goes, per thread, at the smallest and the largest N (agent_threads.py), and
#      the smallest again with a radio wide enough for the largest N's neighbourhoods (the per-agent
#      cost's growth with N at the same work: one line at the end), and one agent's instructions per
#      round at those two ends under callgrind (agent_instructions.py: its work, against its time)
#   4. agent decision latency, Eigen vs libtorch (bench_policy, Google Benchmark medians of 5)
#   5. learner DQN updates/s beside the Python peers (run_learner_bench.sh)
#   6. weight-push latency to all agents of a 25-agent swarm (bench_weights)
#   7. with FIRL_BENCH_FULL=1: wall time of the paper's full training budget (100 episodes x 200
#      rounds, 25 agents), in-process and multi-process (firl train; about 5 and 15+ minutes)
# Usage: bench/run_all.sh [BUILD_DIR] [N ...]    (N for sections 1 and 2, default 25 50 100 200;
#                                                section 3 takes the first and the last, default 25 200)
#   FIRL_BENCH_ONLY="1 3"   runs only those sections (default: all; 7 still needs FIRL_BENCH_FULL=1)
# Build first with the benchmarks on (the default): scripts/build.sh
set -euo pipefail
ONLY=" ${FIRL_BENCH_ONLY:-1 2 3 4 5 6 7} "
[[ $ONLY =~ ^[\ 1-7]+$ ]] || { echo "FIRL_BENCH_ONLY: expected section numbers 1-7 separated by spaces, got '${FIRL_BENCH_ONLY}'" >&2; exit 2; }
want() { [[ $ONLY == *" $1 "* ]]; }
cd "$(dirname "$0")/.."
BUILD="${1:-build}"; shift || true
BIN="$BUILD/bin"
for b in firl firl-agent firl-coordinator bench_weights bench_floor; do
  [[ -x "$BIN/$b" ]] || { echo "missing $BIN/$b: build first (scripts/build.sh)" >&2; exit 1; }
done
if want 1; then
  echo "== 1. swarm round rate =="
  FIRL_BENCH_PROFILE="${FIRL_BENCH_PROFILE:-both}" bench/swarm_bench.sh "$BUILD" "$@"
  echo
fi
if want 2; then
  echo "== 2. the machine's floor under the round (UDP on 127.0.0.1, no DDS) =="
  floor_ns=$(IFS=,; echo "${*:-25,50,100,200}")
  "$BIN/bench_floor" --agents "$floor_ns" || echo "bench_floor failed"
  echo
fi
if want 3; then
  echo "== 3. where an agent's CPU goes, per thread (through the discovery server) =="
  if [[ $# -gt 0 ]]; then ns=("$@"); else ns=(25 200); fi
  ends=("${ns[0]}"); [[ ${#ns[@]} -gt 1 ]] && ends+=("${ns[-1]}")
  threads_log=$(mktemp /tmp/firl-bench-threads.XXXXXX)
  threads_out=$(mktemp /tmp/firl-bench-threads-out.XXXXXX)
  kept_run() {  # SCRIPT LABEL PATTERN FIELD ARGS...: one run of bench/SCRIPT, its output to stdout;
    # field FIELD of its line starting with PATTERN is kept under LABEL
    local script=$1 label=$2 pattern=$3 field=$4; shift 4
    if "bench/$script" --build "$BUILD" --domain $(( 224 + $$ % 6 )) "$@" 2>>"$threads_log" | tee "$threads_out.run"; then
      { grep -m1 "^$pattern" "$threads_out.run" || true; } | awk -v l="$label" -v f="$field" '{print l, $f}' >> "$threads_out"
    else
      echo "$label: $script failed (see $threads_log)"
    fi
  }
  agent_threads() { local label=$1; shift; kept_run agent_threads.py "$label" "per agent and round:" 5 "$@"; }
  same_work() {  # WHAT LABEL_A LABEL_B FORMAT: the kept figures of the first N (wide radio) and the last
    awk -v what="$1" -v a="$2" -v b="$3" -v f="$4" -v na="${ends[0]}" -v nb="${ends[1]}" -v r="$radio" \
      '$1 == a {x = $2} $1 == b {y = $2}
       END {if (x > 0 && y > 0) printf "%s at the same neighbourhoods: N = %s (%d m radio) " f ", N = %s " f ": %.2fx\n", what, na, r, x, nb, y, y / x}' \
      "$threads_out"
  }
  for n in "${ends[@]}"; do agent_threads "$n" --agents "$n"; done
  # The same work at both ends: N = 25's lattice with a 400 m radio gives its agents about N = 200's
  # neighbourhoods (~16-17 messages a round at both, sessions 24-27); measured for those two N only.
  if [[ ${#ends[@]} -gt 1 && ${ends[0]} == 25 && ${ends[1]} == 200 ]]; then
    radio=400
    echo "N = ${ends[0]} again, with a $radio m radio (about N = ${ends[1]}'s neighbourhoods):"
    agent_threads "${ends[0]}w" --agents "${ends[0]}" --world "comm_range: $radio"
    same_work "per-agent CPU per round" "${ends[0]}w" "${ends[1]}" "%.4f ms"
    # The same two agents' work, counted: instructions per round under callgrind (one agent each:
    # an edge agent of N = 25, which with the 400 m radio hears about what N = 200's centre agent does).
    if command -v valgrind >/dev/null && command -v callgrind_control >/dev/null; then
      echo "instructions per round of one agent at each end (agent_instructions.py, callgrind):"
      kept_run agent_instructions.py "i${ends[0]}w" "instructions per agent and round:" 6 \
        --agents "${ends[0]}" --agent 2 --world "comm_range: $radio"
      kept_run agent_instructions.py "i${ends[1]}" "instructions per agent and round:" 6 --agents "${ends[1]}"
      same_work "per-agent instructions per round" "i${ends[0]}w" "i${ends[1]}" "%.1f K"
    else
      echo "(no valgrind: the instruction counts of agent_instructions.py are left out; scripts/install_deps.sh installs it)"
    fi
  fi
  rm -f "$threads_out" "$threads_out.run"
  echo
fi
if want 4; then
  echo "== 4. agent decision latency (8 neighbours, hidden 256) =="
  if [[ -x "$BIN/bench_policy" ]]; then
    "$BIN/bench_policy" --benchmark_format=console 2>/dev/null | grep -E "median|Benchmark" || true
  else
    echo "(bench_policy not built: needs libtorch)"
  fi
  echo
fi
if want 5; then
  echo "== 5. learner updates/s (batch 32 graphs of 25 nodes, hidden 256) =="
  if [[ -x "$BIN/bench_learner" ]]; then bench/run_learner_bench.sh "$BUILD" 2>/dev/null; else echo "(bench_learner not built)"; fi
  echo
fi
if want 6; then
  echo "== 6. weight push latency =="
  FIRL_DOMAIN=$(( 220 + $$ % 10 )) "$BIN/bench_weights" --agents 25 --pushes 20
  echo
fi
if want 7; then
  echo "== 7. full training budget (100 episodes x 200 rounds) =="
  if [[ "${FIRL_BENCH_FULL:-0}" == 1 ]]; then
    out=$(mktemp -d /tmp/firl-bench-full.XXXXXX)
    for agents in inproc processes; do
      start=$(date +%s.%N)
      FIRL_DOMAIN=$(( 212 + $$ % 18 )) "$BIN/firl" train --mode "$agents" --out "$out/$agents" \
        > "$out/$agents.log" 2>&1 || { echo "$agents: failed (see $out/$agents.log)"; continue; }
      rss=$(grep -ho "peak RSS [0-9]* MB" "$out/$agents"/logs/agent_*.log 2>/dev/null | awk '{print $3}' | sort -n |
            awk 'NR == 1 {lo = $1} {hi = $1} END {if (NR) printf ", agents'"'"' peak RSS %s-%s MB", lo, hi}' || true)
      awk -v s="$start" -v e="$(date +%s.%N)" -v a="$agents" -v r="$rss" 'BEGIN {printf "%-10s %8.1f s%s\n", a, e - s, r}'
    done
    sums=$(cd "$out" && sha256sum inproc/policy.safetensors processes/policy.safetensors 2>/dev/null || true)
    if [[ $(grep -c . <<< "$sums") == 2 ]]; then
      sha=$(awk '{print $1}' <<< "$sums" | sort -u)
      if [[ $(wc -l <<< "$sha") == 1 ]]; then echo "both wrote the same policy file (sha256 ${sha:0:16}...)"
      else echo "the two policy files differ:"; echo "$sums"; fi
    fi
  else
    echo "(skipped: set FIRL_BENCH_FULL=1 to run it)"
  fi
fi
