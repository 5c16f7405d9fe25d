#!/usr/bin/env bash
# Multi-host test with network namespaces: one namespace per host on a bridge, the coordinator,
# the learner and the agents each in their own, so all DDS traffic crosses real UDP between
# addresses (the `network` / `discovery-server` profiles have no shared-memory transport).
# Usage: netns_swarm.sh BIN_DIR multicast|discovery-server
# Exit 77 (skipped) without root or network namespaces. Cleans up whatever happens.
set -uo pipefail
BIN="$1"; MODE="$2"
if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null; then echo "SKIP: needs root and iproute2"; exit 77; fi
TAG="f$$"                       # unique names: parallel runs do not collide
BR="${TAG}br"; NS=(); PIDS=()
WORK=$(mktemp -d /tmp/firl-netns.XXXXXX)
cleanup() {
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 1
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for n in "${NS[@]}"; do ip netns del "$n" 2>/dev/null; done
  ip link del "$BR" 2>/dev/null
}
trap cleanup EXIT
if ! ip netns add "${TAG}probe" 2>/dev/null; then echo "SKIP: cannot create network namespaces"; exit 77; fi
ip netns del "${TAG}probe"
ip link add "$BR" type bridge && ip link set "$BR" up || { echo "SKIP: cannot create a bridge"; exit 77; }

# host k: namespace ${TAG}h$k, interface firl0 with 10.77.$$%200.(k+1)/24, multicast route
SUB=$(( $$ % 200 + 20 ))
add_host() {
  local k=$1 n="${TAG}h$1"
  ip netns add "$n"; NS+=("$n")
  ip link add "${TAG}v$k" type veth peer name firl0 netns "$n"
  ip link set "${TAG}v$k" master "$BR" up
  ip -n "$n" addr add "10.77.$SUB.$((k + 1))/24" dev firl0
  ip -n "$n" link set firl0 up multicast on
  ip -n "$n" link set lo up
  ip -n "$n" route add 224.0.0.0/4 dev firl0
}
HOSTS=6   # 0: coordinator, 1: learner, 2..4: agents (3 each), 5: discovery server
for k in $(seq 0 $((HOSTS - 1))); do add_host "$k"; done
# Fast DDS drops interfaces without carrier: wait until every link is up.
for _ in $(seq 1 50); do
  down=0
  for n in "${NS[@]}"; do ip -n "$n" link show firl0 | grep -q LOWER_UP || down=1; done
  [[ $down -eq 0 ]] && break
  sleep 0.1
done
sleep 0.5

SERVER_LINE=""
if [[ $MODE == discovery-server ]]; then
  ip netns exec "${TAG}h5" fast-discovery-server -i 0 -l "10.77.$SUB.6" -p 11811 > "$WORK/server.log" 2>&1 &
  PIDS+=($!)
  SERVER_LINE="  server: 10.77.$SUB.6:11811"
  PROFILE=discovery-server
else
  PROFILE=network
fi
cat > "$WORK/swarm.yaml" <<YAML
world: {lattice_rows: 3, lattice_cols: 3}
episode: {rounds: 20, episodes: 1}
learner: {batch: 4, buffer: 100, weights_every: 5}
coordinator: {discovery_timeout_s: 60, learner_timeout_s: 60, decision_deadline_ms: 2000}
agent: {export_deadline_ms: 1000}
dds:
  profile: $PROFILE
  interfaces: [firl0]
$SERVER_LINE
YAML
export FIRL_DOMAIN=$(( $$ % 100 + 100 ))
ip netns exec "${TAG}h1" "$BIN/firl-learner" --config "$WORK/swarm.yaml" --out "$WORK/run" > "$WORK/learner.log" 2>&1 &
PIDS+=($!)
for id in $(seq 0 8); do
  host=$(( 2 + id / 3 ))
  ip netns exec "${TAG}h$host" "$BIN/firl-agent" --config "$WORK/swarm.yaml" --id "$id" > "$WORK/agent_$id.log" 2>&1 &
  PIDS+=($!)
done
ip netns exec "${TAG}h0" "$BIN/firl-coordinator" --config "$WORK/swarm.yaml" --mode train --out "$WORK/run" > "$WORK/coordinator.log" 2>&1 &
CPID=$!; PIDS+=($CPID)
rc=0
for _ in $(seq 1 240); do kill -0 $CPID 2>/dev/null || break; sleep 0.5; done
if kill -0 $CPID 2>/dev/null; then echo "FAIL: the coordinator did not finish"; rc=1; else wait $CPID; rc=$?; fi
cat "$WORK/coordinator.log"
rows=$(grep -c '^0,' "$WORK/run/steps.csv" 2>/dev/null || echo 0)
held=$(awk -F, 'NR > 1 {s += $6} END {print s + 0}' "$WORK/run/steps.csv" 2>/dev/null || echo -1)
present=$(grep -c "all 9 agents present" "$WORK/coordinator.log")
echo "mode=$MODE coordinator_exit=$rc rounds=$rows held=$held agents_present=$present"
# Nothing may have used shared memory: every participant ran the UDP-only profile.
others=$(grep -h "joined domain" "$WORK"/agent_*.log | grep -vc "(profile $PROFILE" || true)
[[ "$others" == 0 ]] || { echo "FAIL: $others agents ran another profile"; rc=1; }
[[ $rc -eq 0 && $rows -eq 20 && $present -eq 1 && $held -eq 0 ]] || { echo "FAIL"; tail -n 5 "$WORK"/agent_0.log "$WORK/learner.log"; exit 1; }
echo PASS
rm -rf "$WORK"
