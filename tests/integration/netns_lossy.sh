#!/usr/bin/env bash
# Lossy network: Fast DDS's test transport drops 10 % and 30 % of data messages (inside a network
# namespace this test creates, with loopback only). A 9-agent evaluation episode must complete
# and the field must still converge; prints the coverage cost against the lossless run. With
# patient deadlines, 30 % loss must not change the trajectory at all (exports re-sent).
# Usage: netns_lossy.sh BIN_DIR. Exit 77 (skipped) without root or namespaces.
set -uo pipefail
BIN="$1"
if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null; then echo "SKIP: needs root and iproute2"; exit 77; fi
NS="firl-lossy-$$"
WORK=$(mktemp -d /tmp/firl-lossy.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null; done
  ip netns del "$NS" 2>/dev/null
}
trap cleanup EXIT
ip netns add "$NS" 2>/dev/null || { echo "SKIP: cannot create a network namespace"; exit 77; }
ip -n "$NS" link set lo up
ROUNDS=60
declare -A COV
rc=0
for drop in 0 10 30; do
  cat > "$WORK/swarm_$drop.yaml" <<YAML
world: {lattice_rows: 3, lattice_cols: 3, phenomena: [{center: [300, 300]}]}
episode: {rounds: $ROUNDS, episodes: 1}
agent: {policy: field-following, export_deadline_ms: 100}
coordinator: {discovery_timeout_s: 60, decision_deadline_ms: 300}
dds: {test_drop_percent: $drop}
YAML
  export FIRL_DOMAIN=$(( 60 + drop ))
  PIDS=()
  for id in $(seq 0 8); do
    ip netns exec "$NS" "$BIN/firl-agent" --config "$WORK/swarm_$drop.yaml" --id "$id" > "$WORK/agent_${drop}_$id.log" 2>&1 &
    PIDS+=($!)
  done
  ip netns exec "$NS" "$BIN/firl-coordinator" --config "$WORK/swarm_$drop.yaml" --mode eval --out "$WORK/run_$drop" \
    > "$WORK/coordinator_$drop.log" 2>&1
  crc=$?
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 1
  rows=$(grep -c '^0,' "$WORK/run_$drop/steps.csv" 2>/dev/null || echo 0)
  cov=$(awk -F, 'NR == 2 {print $3}' "$WORK/run_$drop/episodes.csv" 2>/dev/null)
  held=$(awk -F, 'NR == 2 {print $8}' "$WORK/run_$drop/episodes.csv" 2>/dev/null)
  COV[$drop]=${cov:-0}
  echo "drop=${drop}% coordinator_exit=$crc rounds=$rows final_coverage=${cov:-?} held_decisions=${held:-?}"
  [[ $crc -eq 0 && $rows -eq $ROUNDS ]] || { echo "FAIL: the episode did not complete at ${drop}% loss"; tail -n 3 "$WORK/coordinator_$drop.log"; rc=1; }
done
for drop in 10 30; do
  awk -v a="${COV[0]}" -v b="${COV[$drop]}" -v d="$drop" 'BEGIN {printf "coverage cost at %s%% loss: %.3f -> %.3f (%+.1f points)\n", d, a, b, 100 * (b - a)}'
  # The field still converges: the swarm still reaches the phenomenon (at least half the lossless coverage).
  awk -v a="${COV[0]}" -v b="${COV[$drop]}" 'BEGIN {exit !(b >= 0.5 * a && a > 0)}' || { echo "FAIL: the swarm did not converge at ${drop}% loss"; rc=1; }
done
# Loss must not change what the swarm does when the deadlines leave time for repair: reliable
# topics are repaired by DDS, best-effort exports by the agents' re-sends, best-effort decisions
# by the coordinator's re-sent perceptions, which an agent that has decided answers with its
# decision again (agent/resend_schedule.hpp). With deadlines of seconds, 30 % loss gives
# the same trajectory, round by round, as no loss.
for drop in 0 30; do
  cat > "$WORK/patient_$drop.yaml" <<YAML
world: {lattice_rows: 3, lattice_cols: 3, phenomena: [{center: [300, 300]}]}
episode: {rounds: 40, episodes: 1}
agent: {policy: field-following, export_deadline_ms: 10000}
coordinator: {discovery_timeout_s: 60, decision_deadline_ms: 20000}
dds: {test_drop_percent: $drop}
YAML
  export FIRL_DOMAIN=$(( 100 + drop ))
  PIDS=()
  for id in $(seq 0 8); do
    ip netns exec "$NS" "$BIN/firl-agent" --config "$WORK/patient_$drop.yaml" --id "$id" > "$WORK/patient_agent_${drop}_$id.log" 2>&1 &
    PIDS+=($!)
  done
  started=$SECONDS
  ip netns exec "$NS" "$BIN/firl-coordinator" --config "$WORK/patient_$drop.yaml" --mode eval --out "$WORK/patient_$drop" \
    > "$WORK/patient_coordinator_$drop.log" 2>&1
  crc=$?
  echo "patient deadlines at ${drop}% loss: 40 rounds in $(( SECONDS - started )) s (with discovery)"
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  [[ $crc -eq 0 ]] || { echo "FAIL: the patient episode did not complete at ${drop}% loss"; tail -n 3 "$WORK/patient_coordinator_$drop.log"; rc=1; }
done
resent=$(grep -ho "[0-9]* re-sent)" "$WORK"/patient_agent_30_*.log | awk '{s += $1} END {print s + 0}')
held=$(awk -F, 'NR == 2 {print $8}' "$WORK/patient_30/episodes.csv" 2>/dev/null)
repaired=$(grep -ho "[0-9]* perceptions re-sent" "$WORK/patient_coordinator_30.log" | awk '{s += $1} END {print s + 0}')
answered=$(grep -ho "[0-9]* decisions re-sent" "$WORK"/patient_agent_30_*.log | awk '{s += $1} END {print s + 0}')
echo "patient deadlines at 30% loss: ${held:-?} held decisions, $resent exports re-sent by the agents," \
  "$repaired perceptions re-sent by the coordinator, $answered decisions re-sent by the agents"
if cmp -s "$WORK/patient_0/steps.csv" "$WORK/patient_30/steps.csv"; then
  echo "patient deadlines: 30% loss gives the same 40 rounds as no loss"
else
  echo "FAIL: with patient deadlines, 30% loss changed the trajectory"; diff "$WORK/patient_0/steps.csv" "$WORK/patient_30/steps.csv" | head -5; rc=1
fi
[[ $resent -gt 0 ]] || { echo "FAIL: at 30% loss no agent re-sent an export (was any lost?)"; rc=1; }
[[ $repaired -gt 0 ]] || { echo "FAIL: at 30% loss the coordinator re-sent no perception (was none lost?)"; rc=1; }
[[ $answered -gt 0 ]] || { echo "FAIL: at 30% loss no agent answered a re-sent perception with its decision"; rc=1; }
[[ $rc -eq 0 ]] && echo PASS && rm -rf "$WORK"
exit $rc
