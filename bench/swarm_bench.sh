#!/usr/bin/env bash
# Swarm benchmark: synchronous round rate with a fixed (field-following) policy for N agent
# processes and in-process, discovery time, and peak RSS per agent process. Prints one table.
# Usage: bench/swarm_bench.sh [BUILD_DIR] [N ...]     (default N: 25 50 100)
# Every run uses its own DDS domain on the local (loopback/shared-memory) profile.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"; shift || true
NS=("$@"); [[ ${#NS[@]} -eq 0 ]] && NS=(25 50 100)
BIN="$BUILD/bin"
OUT=$(mktemp -d /tmp/firl-swarm-bench.XXXXXX)
ROUNDS="${FIRL_BENCH_ROUNDS:-200}"
domain=180
printf "machine: %s, %s cores\n" "$(uname -r)" "$(nproc)"
printf "%-6s %-10s %12s %12s %14s %16s\n" "N" "mode" "discovery_s" "rounds/s" "ms/round/agent" "agent_peak_RSS_MB"
for n in "${NS[@]}"; do
  cols=$(( n >= 10 ? 10 : n )); rows=$(( (n + cols - 1) / cols ))
  for mode in processes inproc; do
    domain=$((domain + 1))
    dir="$OUT/n${n}_$mode"; mkdir -p "$dir"
    agents=$([[ $mode == processes ]] && echo processes || echo inproc)
    cat > "$dir/swarm.yaml" <<YAML
world: {lattice_rows: $rows, lattice_cols: $cols}
episode: {rounds: $ROUNDS, episodes: 1}
agent: {policy: field-following}
coordinator: {discovery_timeout_s: 120, decision_deadline_ms: 2000}
launch: {mode: eval, agents: $agents, out: $dir/run}
YAML
    FIRL_DOMAIN=$domain "$BIN/firl" launch "$dir/swarm.yaml" > "$dir/launch.log" 2>&1 || { echo "N=$n $mode failed: $dir"; continue; }
    wall=$(awk -F, 'NR==2 {print $10}' "$dir/run/episodes.csv")
    disc=$(grep -o "present after [0-9.]*" "$dir/run/logs/coordinator.log" | awk '{print $3}' || true)
    rss=$(grep -ho "peak RSS [0-9]*" "$dir"/run/logs/agent_*.log 2>/dev/null | awk '{print $3}' | sort -n | awk '{a[NR]=$1} END {if (NR) print a[int((NR+1)/2)]; else print "-"}')
    awk -v n="$n" -v m="$mode" -v w="$wall" -v d="${disc:--}" -v r="$rss" -v R="$ROUNDS" \
      'BEGIN {printf "%-6s %-10s %12s %12.1f %14.3f %16s\n", n, m, d, R / w, 1000 * w / R / n, r}'
  done
done
echo "(logs in $OUT)"
