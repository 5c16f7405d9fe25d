#!/usr/bin/env bash
# Swarm benchmark: synchronous round rate with a fixed policy for N agent processes and
# in-process, the time until all have discovered each other, exports received per agent per round
# (scoped by the radio, and unscoped for comparison), CPU time (with the discovery server's, when
# there is one), and peak RSS per agent process.
# Prints one table. Every run uses its own DDS domain on loopback (and shared memory) only.
#
# Usage: bench/swarm_bench.sh [BUILD_DIR] [N ...]              (default N: 25 50 100 200)
#   FIRL_BENCH_ROUNDS    rounds per episode (default 200)
#   FIRL_BENCH_EPISODES  episodes per run (default 2): rounds/s is the first episode's, from round
#                        0 (its first rounds wait for the last matches); steady_r/s the median of
#                        the later episodes' (the swarm is linked; each starts with an episode start)
#   FIRL_BENCH_ALL_NS    N also run with unscoped exports (default "25 100")
#   FIRL_BENCH_PROFILE   local (default: loopback UDP) | local-shm (shared memory + loopback
#                        UDP) | discovery-server (firl launch starts fast-discovery-server on 127.0.0.1,
#                        loopback UDP only) | both (local, discovery-server) | all three
#   FIRL_BENCH_POLICY    random (default: the lattice density stays put, so neighbourhoods keep
#                        their size as N grows) | field-following (the swarm gathers on the phenomenon)
#   FIRL_BENCH_DISCOVERY_S  give up on a run whose agents are not all present after this (default 120)
#   FIRL_BENCH_SCOPE_BY  auto (default: topic with the discovery server, else partition) | partition
#                        | topic: dds.scope_by, per-agent traffic in a partition of one topic or on
#                        a topic of its own per agent
#   FIRL_BENCH_DDS       more dds keys for every run, e.g. "filter_exports: false" (an A/B)
#   FIRL_BENCH_AGENT     more agent keys for every run, e.g. "round_thread: main" (an A/B)
# The world is the case study's lattice (200 m cells), grown with N (5x5, 5x10, 10x10, 10x20),
# so density is the same at every N.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"; shift || true
NS=("$@"); [[ ${#NS[@]} -eq 0 ]] && NS=(25 50 100 200)
BIN="$(cd "$BUILD/bin" && pwd)"
OUT=$(mktemp -d /tmp/firl-swarm-bench.XXXXXX)
ROUNDS="${FIRL_BENCH_ROUNDS:-200}"
EPISODES="${FIRL_BENCH_EPISODES:-2}"
[[ $EPISODES =~ ^[1-9][0-9]*$ ]] || { echo "FIRL_BENCH_EPISODES: expected a positive integer, got '$EPISODES'" >&2; exit 2; }
ALL_NS=" ${FIRL_BENCH_ALL_NS:-25 100} "
POLICY="${FIRL_BENCH_POLICY:-random}"
DISC="${FIRL_BENCH_DISCOVERY_S:-120}"
SCOPE_BY="${FIRL_BENCH_SCOPE_BY:-auto}"
[[ $SCOPE_BY == auto || $SCOPE_BY == partition || $SCOPE_BY == topic ]] ||
  { echo "FIRL_BENCH_SCOPE_BY: expected auto, partition or topic, got '$SCOPE_BY'" >&2; exit 2; }
case "${FIRL_BENCH_PROFILE:-local}" in
  local|local-shm|discovery-server) PROFILES=("${FIRL_BENCH_PROFILE:-local}") ;;
  both) PROFILES=(local discovery-server) ;; all) PROFILES=(local local-shm discovery-server) ;;
  *) echo "FIRL_BENCH_PROFILE: expected local, local-shm, discovery-server, both or all, got '${FIRL_BENCH_PROFILE}'" >&2; exit 2 ;;
esac
# Each run takes the next domain of 212-229, round the window (tests use up to 211, the view
# browser's): a domain past 229 has too few ports for a few hundred agents on one host (230 holds
# 313 participants, 231 188, 232 63: dds/participant.hpp), which firl launch refuses.
domain_next=$(( $$ % 18 ))

printf "machine: %s, %s cores, %s; policy %s, %s episodes x %s rounds per run\n" "$(uname -r)" "$(nproc)" \
  "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')" "$POLICY" "$EPISODES" "$ROUNDS"
FMT="%-5s %-10s %-16s %-16s %11s %10s %10s %14s %13s %6s %10s %9s"
printf "$FMT\n" "N" "mode" "profile" "scope" "discovery_s" "rounds/s" "steady_r/s" "ms/round/agent" "exports/agent" \
  "known" "agent_MB" "cpu_s"

median() {  # FORMAT: the median of the numbers on stdin (the lower one of an even count), or "-"
  sort -g | awk -v f="$1" '{a[NR]=$1} END {if (NR) printf f, a[int((NR+1)/2)]; else print "-"}'
}

failure_reason() {  # DIR: firl's or the coordinator's first error (why the run failed), else the coordinator's last line
  { grep -a -h -m1 "error:" "$1/launch.log" "$1/run/logs/coordinator.log" 2>/dev/null || tail -1 "$1/run/logs/coordinator.log" 2>/dev/null; } |
    head -1 | sed 's/^firl[a-z-]*: error: //' | cut -c1-110
}

run_one() {  # n mode profile scope
  local n=$1 mode=$2 profile=$3 scope=$4
  local rows cols  # a square-ish lattice of exactly n agents
  rows=$(awk -v n="$n" 'BEGIN {r = int(sqrt(n)); while (n % r) r--; print r}'); cols=$(( n / rows ))
  domain=$(( 212 + domain_next % 18 )); domain_next=$(( domain_next + 1 ))
  local dir="$OUT/n${n}_${mode}_${profile}_${scope}"; mkdir -p "$dir"
  local dds="export_scope: $scope, scope_by: $SCOPE_BY, profile: $profile${FIRL_BENCH_DDS:+, $FIRL_BENCH_DDS}"
  local server=""
  if [[ $profile == discovery-server ]]; then  # firl launch starts the server (held to 127.0.0.1)
    dds+=", server: \"127.0.0.1:$(( 12000 + domain ))\", interfaces: [127.0.0.1]"
    server=", discovery_server: true"
  fi
  cat > "$dir/swarm.yaml" <<YAML
world: {lattice_rows: $rows, lattice_cols: $cols}
episode: {rounds: $ROUNDS, episodes: $EPISODES}
agent: {policy: $POLICY, export_deadline_ms: 5000${FIRL_BENCH_AGENT:+, $FIRL_BENCH_AGENT}}
coordinator: {discovery_timeout_s: $DISC, decision_deadline_ms: 10000}
dds: {$dds}
launch: {mode: eval, agents: $mode, out: $dir/run, max_restarts: 0$server}
YAML
  local ok=1
  FIRL_DOMAIN=$domain /usr/bin/time -f "%U %S" -o "$dir/time" "$BIN/firl" launch "$dir/swarm.yaml" > "$dir/launch.log" 2>&1 || ok=0
  local cpu; cpu=$(tail -1 "$dir/time" 2>/dev/null | awk '{printf "%.1f", $1 + $2}' || echo -)
  local disc; disc=$(grep -ho "present after [0-9.]*" "$dir/run/logs/coordinator.log" 2>/dev/null | awk '{printf "%.2f", $3}' || true)
  local label="$scope" by  # the scope as shown: radio/topic, all/partition (as the agents report it)
  by=$(grep -hom1 "(scope [a-z]* by [a-z]*" "$dir"/run/logs/agent_*.log 2>/dev/null | head -1 | awk '{print $4}' || true)
  [[ $mode == processes ]] && label="$scope/${by:-$SCOPE_BY}"
  if [[ $ok == 0 || ! -s "$dir/run/episodes.csv" ]]; then
    printf "$FMT   failed: %s\n" "$n" "$mode" "$profile" "$label" "${disc:-none}" - - - - - - "$cpu" \
      "$(failure_reason "$dir")"
    return
  fi
  local wall steady  # episodes.csv: wall_s is column 10; the first episode, then the median of the others
  wall=$(awk -F, 'NR==2 {print $10}' "$dir/run/episodes.csv")
  steady=$(awk -F, -v R="$ROUNDS" 'NR>2 && $10 > 0 {print R / $10}' "$dir/run/episodes.csv" | median "%.1f")
  local rss heard known
  rss=$(grep -ho "peak RSS [0-9]*" "$dir"/run/logs/agent_*.log 2>/dev/null | awk '{print $3}' | median "%s" || true)
  heard=$(grep -ho "exports heard [0-9.]*" "$dir"/run/logs/agent_*.log 2>/dev/null | awk '{print $3}' | median "%.1f" || true)
  known=$(grep -ho "[0-9]* participants known$" "$dir"/run/logs/agent_*.log 2>/dev/null | awk '{print $1}' | median "%s" || true)
  awk -v n="$n" -v m="$mode" -v p="$profile" -v s="$label" -v w="$wall" -v d="${disc:--}" -v r="$rss" -v h="$heard" \
      -v k="${known:--}" -v R="$ROUNDS" -v c="$cpu" -v st="$steady" -v f="$FMT" \
    'BEGIN {printf f "\n", n, m, p, s, d, sprintf("%.1f", R / w), st, sprintf("%.3f", 1000 * w / R / n), h, k, r, c}'
}

for n in "${NS[@]}"; do
  for profile in "${PROFILES[@]}"; do
    run_one "$n" processes "$profile" radio
    if [[ "$ALL_NS" == *" $n "* ]]; then run_one "$n" processes "$profile" all; fi
  done
  run_one "$n" inproc local radio
done
echo "(rounds/s and ms/round/agent: the first episode, from round 0; steady_r/s: median of the later episodes;"
echo " exports/agent: median over agents of exports received per round; known: median over agents of the"
echo " participants an agent's discovery knows at its end; agent_MB: median peak RSS;"
echo " cpu_s: user+sys of the whole run including discovery; logs in $OUT)"
