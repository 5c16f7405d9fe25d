#!/usr/bin/env bash
# Swarm benchmark: synchronous round rate with a fixed (field-following) policy for N agent
# processes and in-process, discovery time, and peak RSS per agent process. Prints one table.
# Usage: bench/swarm_bench.sh [--security] [BUILD_DIR] [N ...]     (default N: 25 50 100)
#   --security: the cost of DDS-Security instead. For each N the same swarm of agent processes
#               runs without (plain) and with dds.security (secure: a PKI made here with
#               scripts/make_security.sh), FIRL_BENCH_REPEATS times each (default 3), alternating
#               plain and secure; prints every run, then the medians and the ratio secure/plain
#               of ms per round and of discovery time.
# Every run uses its own DDS domain (from FIRL_BENCH_DOMAIN, default 181) on the local
# (loopback/shared-memory) profile. FIRL_BENCH_ROUNDS (200) rounds per run; a swarm not complete
# after FIRL_BENCH_DISCOVERY_S (120) seconds is a failed run.
set -euo pipefail
cd "$(dirname "$0")/.."
security=0
if [[ "${1:-}" == "--security" ]]; then security=1; shift; fi
BUILD="${1:-build}"; shift || true
NS=("$@"); [[ ${#NS[@]} -eq 0 ]] && NS=(25 50 100)
BIN="$BUILD/bin"
OUT=$(mktemp -d /tmp/firl-swarm-bench.XXXXXX)
ROUNDS="${FIRL_BENCH_ROUNDS:-200}"
REPEATS="${FIRL_BENCH_REPEATS:-3}"
domain=${FIRL_BENCH_DOMAIN:-181}

median() { sort -g | awk '{a[NR] = $1} END {if (NR == 0) print "-"; else if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

# run DOMAIN N MODE [SECURITY_YAML]: one launch; prints "discovery_s rounds/s ms/round/agent
# rss_MB" (nothing when it failed; its folder is named on stderr).
run() {
  local domain=$1 n=$2 mode=$3 security_yaml=${4:-}
  local cols=$(( n >= 10 ? 10 : n ))
  local rows=$(( (n + cols - 1) / cols ))
  local agents
  agents=$([[ $mode == inproc ]] && echo inproc || echo processes)
  local dir="$OUT/n${n}_${mode}_d$domain"
  mkdir -p "$dir"
  cat > "$dir/swarm.yaml" <<YAML
world: {lattice_rows: $rows, lattice_cols: $cols}
episode: {rounds: $ROUNDS, episodes: 1}
agent: {policy: field-following}
coordinator: {discovery_timeout_s: ${FIRL_BENCH_DISCOVERY_S:-120}, decision_deadline_ms: 2000}
launch: {mode: eval, agents: $agents, out: $dir/run}
$security_yaml
YAML
  FIRL_DOMAIN=$domain "$BIN/firl" launch "$dir/swarm.yaml" > "$dir/launch.log" 2>&1 || { echo "N=$n $mode failed: $dir" >&2; return 0; }
  local wall disc rss
  wall=$(awk -F, 'NR==2 {print $10}' "$dir/run/episodes.csv")
  disc=$(grep -o "present after [0-9.]*" "$dir/run/logs/coordinator.log" | awk '{print $3}' || true)
  rss=$(grep -ho "peak RSS [0-9]*" "$dir"/run/logs/agent_*.log 2>/dev/null | awk '{print $3}' | median)
  awk -v n="$n" -v w="$wall" -v d="${disc:--}" -v r="$rss" -v R="$ROUNDS" \
    'BEGIN {printf "%s %.1f %.3f %s\n", d, R / w, 1000 * w / R / n, r}'
}

printf "machine: %s, %s cores\n" "$(uname -r)" "$(nproc)"
row() { printf "%-6s %-10s %12s %12s %14s %16s\n" "$@"; }
row "N" "mode" "discovery_s" "rounds/s" "ms/round/agent" "agent_peak_RSS_MB"

if [[ $security -eq 0 ]]; then
  for n in "${NS[@]}"; do
    for mode in processes inproc; do
      r=$(run "$domain" "$n" "$mode"); domain=$((domain + 1))
      # shellcheck disable=SC2086
      if [[ -n "$r" ]]; then row "$n" "$mode" $r; fi
    done
  done
  echo "(logs in $OUT)"
  exit 0
fi

# --security: one PKI for the largest swarm (the lattice rounds N up to full rows), then plain
# and secure runs alternating.
max_n=0
for n in "${NS[@]}"; do
  cols=$(( n >= 10 ? 10 : n )); agents=$(( (n + cols - 1) / cols * cols ))
  (( agents > max_n )) && max_n=$agents
done
scripts/make_security.sh "$OUT/pki" "$max_n" > "$OUT/make_security.log"
secure_yaml="dds: {security: {enabled: true, dir: $OUT/pki}}"
summary=()
for n in "${NS[@]}"; do
  : > "$OUT/n${n}_plain.txt"; : > "$OUT/n${n}_secure.txt"
  for ((k = 0; k < REPEATS; ++k)); do
    for mode in plain secure; do
      r=$(run "$domain" "$n" "$mode" "$([[ $mode == secure ]] && echo "$secure_yaml")"); domain=$((domain + 1))
      if [[ -z "$r" ]]; then continue; fi
      # shellcheck disable=SC2086
      row "$n" "$mode" $r
      echo "$r" >> "$OUT/n${n}_$mode.txt"
    done
  done
  # Medians per mode (columns: discovery, rounds/s, ms/round/agent).
  med() { awk -v c="$2" '{print $c}' "$OUT/n${n}_$1.txt" | grep -v '^-$' | median; }
  summary+=("$(awk -v n="$n" -v pk="$(wc -l < "$OUT/n${n}_plain.txt")" -v sk="$(wc -l < "$OUT/n${n}_secure.txt")" \
                   -v k="$REPEATS" -v pd="$(med plain 1)" -v pr="$(med plain 2)" \
                   -v sd="$(med secure 1)" -v sr="$(med secure 2)" 'BEGIN {
      if (pr == "-" || sr == "-") { printf "N=%s: no median (a mode failed every run)", n; exit }
      printf "N=%s, medians of %d plain and %d secure runs (of %d each): plain %.1f rounds/s (%.2f ms/round), " \
             "secure %.1f rounds/s (%.2f ms/round): ms/round x%.2f; discovery %.2f s -> %.2f s", \
             n, pk, sk, k, pr, 1000 / pr, sr, 1000 / sr, pr / sr, pd, sd }')")
done
echo
printf '%s\n' "${summary[@]}"
echo "(logs in $OUT)"
