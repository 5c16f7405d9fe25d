#!/usr/bin/env bash
# Container integration test: the netns_swarm.sh topology in real containers with podman.
# A coordinator, a learner and 6 agents (2x3 lattice, `--id auto`), each in its own container on a
# podman network the test creates, DDS over UDP on the containers' eth0 (`network` profile,
# multicast discovery, no shared memory). The host-built binaries (BIN_DIR) and the DDS profiles
# are bind-mounted read-only: nothing is compiled in a container.
#
# Usage: container_swarm.sh BIN_DIR
# Checks: the coordinator finishes with "all 6 agents present", steps.csv has 15 rows with held 0,
# every agent ran the `network` profile, and a weight push of the learner (a version newer than
# the first one) reached every agent container.
#
# Images (built once, reused while their inputs are the same):
#   localhost/firl-it-base:HASH     debootstrap --variant=minbase bookworm, imported
#   localhost/firl-it-runtime:HASH  + the runtime libraries the binaries link (Fast DDS, yaml-cpp,
#                                     libtorch, OpenBLAS), installed with apt from the same mirror
# HASH covers the suite, the variant, the mirror and the package list. The mirror is read from
# this machine's apt sources (FIRL_MIRROR overrides it).
#
# Environment: FIRL_MIRROR (Debian mirror URL), FIRL_CT_KEEP=1 (keep the run folder),
# FIRL_CT_NO_INSTALL=1 (never call apt-get on the host), FIRL_CT_TIMEOUT (seconds, default 240).
# Exit: 0 pass, 1 fail, 77 skipped (not root, no podman/debootstrap and cannot install them).
set -uo pipefail

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.1f", b - a}'; }

[[ $# -eq 1 ]] || { echo "usage: $0 BIN_DIR" >&2; exit 2; }
[[ -d $1 ]] || fail "no such directory: $1"
BIN=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PROFILES="$SRC/idl/profiles/firl_profiles.xml"
[[ $(id -u) -eq 0 ]] || skip "needs root (podman with a bridge network, debootstrap)"
[[ -x $BIN/firl-learner ]] || skip "no $BIN/firl-learner (a FIRL_WITH_TORCH=OFF build?)"
for b in firl-agent firl-coordinator; do [[ -x $BIN/$b ]] || fail "no executable $BIN/$b"; done
[[ -r $PROFILES ]] || fail "no DDS profiles at $PROFILES"
T_ALL=$(now)

# --- tools: podman, runc, debootstrap (and podman-compose for docker/compose.yaml users) --------
need=()
for t in podman:podman runc:runc debootstrap:debootstrap podman-compose:podman-compose; do
  command -v "${t%%:*}" >/dev/null || need+=("${t##*:}")
done
if [[ ${#need[@]} -gt 0 ]]; then
  [[ ${FIRL_CT_NO_INSTALL:-0} == 1 ]] && skip "missing ${need[*]} (FIRL_CT_NO_INSTALL=1)"
  command -v apt-get >/dev/null || skip "missing ${need[*]} and no apt-get"
  echo "[ct] installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -q && apt-get install -y -q --no-install-recommends "${need[@]}"; } > /tmp/firl-ct-apt.log 2>&1 ||
    skip "cannot install ${need[*]} (see /tmp/firl-ct-apt.log)"
fi
for t in podman runc debootstrap; do command -v "$t" >/dev/null || skip "$t is not available"; done

# --- state and cleanup ------------------------------------------------------------------------------
TAG="firl-ct-$$-$RANDOM"            # unique names: parallel runs do not collide
NET="$TAG"
TMP=$(mktemp -d /tmp/firl-ct.XXXXXX)
WORK="$TMP/work"; mkdir -p "$WORK/config" "$WORK/runs" "$WORK/logs"
cleanup() {
  local ids
  ids=$(podman ps -aq --filter "label=firl-ct=$TAG" 2>/dev/null)
  [[ -n $ids ]] && podman rm -f -t 2 $ids >/dev/null 2>&1
  podman network exists "$NET" 2>/dev/null && podman network rm -f "$NET" >/dev/null 2>&1
  # debootstrap mounts /proc etc. inside its target while it runs: never descend into them
  if [[ -d $TMP/rootfs ]]; then
    findmnt -rn -o TARGET | grep "^$TMP/rootfs" | sort -r | while read -r m; do umount -l "$m"; done
  fi
  if [[ ${FIRL_CT_KEEP:-0} == 1 ]]; then echo "[ct] kept $WORK"; rm -rf --one-file-system "$TMP/rootfs"
  else rm -rf --one-file-system "$TMP"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# podman configured for this machine: no default ulimits, cgroupfs, runc (ENVIRONMENT.md)
cat > "$TMP/containers.conf" <<'CONF'
[containers]
default_ulimits = []

[engine]
cgroup_manager = "cgroupfs"
CONF
export CONTAINERS_CONF="$TMP/containers.conf"
pm() { podman --runtime runc "$@"; }

# --- the mirror, from this machine's apt sources -----------------------------------------------------
apt_mirror() {
  local f m
  # deb822 (*.sources): the first URI of an enabled `deb` stanza whose Suites name `bookworm`
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -r $f ]] || continue
    m=$(awk 'BEGIN { RS = ""; FS = "\n" }
      { uris = ""; suites = ""; types = ""; on = 1
        for (i = 1; i <= NF; i++) {
          if ($i ~ /^URIs:/)    { uris = $i; sub(/^URIs:[ \t]*/, "", uris) }
          if ($i ~ /^Suites:/)  { suites = $i " " }
          if ($i ~ /^Types:/)   { types = $i " " }
          if ($i ~ /^Enabled:[ \t]*no/) on = 0
        }
        if (on && types ~ /[ \t]deb[ \t]/ && suites ~ /[ \t]bookworm[ \t]/) { split(uris, u, /[ \t]+/); print u[1]; exit }
      }' "$f")
    [[ -n $m ]] && { echo "$m"; return; }
  done
  # one-line format: deb [options] URI bookworm components
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [[ -r $f ]] || continue
    m=$(awk '$1 == "deb" { i = 2; if ($i ~ /^\[/) { while ($i !~ /\]$/ && i < NF) i++; i++ }
                           if ($(i + 1) == "bookworm") { print $i; exit } }' "$f")
    [[ -n $m ]] && { echo "$m"; return; }
  done
}
MIRROR=${FIRL_MIRROR:-$(apt_mirror)}
[[ -n $MIRROR ]] || skip "no Debian bookworm mirror in the apt sources (set FIRL_MIRROR)"

# --- images (cached by name + hash of the inputs; a lock serialises concurrent builds) -------------
RUNTIME_PKGS="libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 libtorch1.13 libopenblas0-pthread"
BASE_KEY=$(printf 'v1 bookworm minbase %s' "$MIRROR" | sha256sum | cut -c1-12)
RT_KEY=$(printf 'v1 %s %s' "$BASE_KEY" "$RUNTIME_PKGS" | sha256sum | cut -c1-12)
BASE_IMG="localhost/firl-it-base:$BASE_KEY"
RT_IMG="localhost/firl-it-runtime:$RT_KEY"

exec 9> /tmp/firl-ct-images.lock
flock -w 1800 9 || fail "timed out waiting for another run's image build (/tmp/firl-ct-images.lock)"
T_IMG=$(now)
if pm image exists "$RT_IMG"; then
  IMG_STATE="cached"
else
  IMG_STATE="built"
  if ! pm image exists "$BASE_IMG"; then
    echo "[ct] building $BASE_IMG: debootstrap --variant=minbase bookworm from $MIRROR"
    t=$(now)
    debootstrap --variant=minbase bookworm "$TMP/rootfs" "$MIRROR" > "$WORK/logs/debootstrap.log" 2>&1 ||
      { tail -n 20 "$WORK/logs/debootstrap.log"; fail "debootstrap failed"; }
    tar -C "$TMP/rootfs" -c . | pm import -q - "$BASE_IMG" > /dev/null || fail "podman import failed"
    rm -rf --one-file-system "$TMP/rootfs"
    echo "[ct] base image: $(since "$t") s"
  fi
  echo "[ct] building $RT_IMG: $RUNTIME_PKGS"
  t=$(now)
  pm rm -f "$TAG-build" > /dev/null 2>&1
  pm run --name "$TAG-build" --label "firl-ct=$TAG" -e DEBIAN_FRONTEND=noninteractive "$BASE_IMG" \
     sh -c "apt-get update -q && apt-get install -y -q --no-install-recommends $RUNTIME_PKGS \
            && apt-get clean && rm -rf /var/lib/apt/lists/*" > "$WORK/logs/runtime-image.log" 2>&1 ||
    { tail -n 20 "$WORK/logs/runtime-image.log"; fail "installing the runtime packages failed"; }
  pm commit -q "$TAG-build" "$RT_IMG" > /dev/null || fail "podman commit failed"
  pm rm -f "$TAG-build" > /dev/null
  echo "[ct] runtime image: $(since "$t") s"
fi
flock -u 9
IMG_S=$(since "$T_IMG")
# every library the binaries link is in the image
missing=$(pm run --rm --label "firl-ct=$TAG" -v "$BIN:/opt/firl/bin:ro" "$RT_IMG" \
          sh -c 'for b in firl-agent firl-coordinator firl-learner; do ldd /opt/firl/bin/$b | grep "not found"; done')
[[ -z $missing ]] || fail "libraries missing in $RT_IMG: $missing"

# --- the swarm ------------------------------------------------------------------------------------
cat > "$WORK/config/swarm.yaml" <<'YAML'
world: {lattice_rows: 2, lattice_cols: 3}
episode: {rounds: 15, episodes: 1}
learner: {batch: 4, buffer: 100, weights_every: 3}
coordinator: {discovery_timeout_s: 60, learner_timeout_s: 60, decision_deadline_ms: 2000}
agent: {export_deadline_ms: 1000}
dds:
  profile: network
  interfaces: [eth0]
YAML
N=6
DOMAIN=$(( $$ % 100 + 100 ))
pm network create --label "firl-ct=$TAG" "$NET" > /dev/null || fail "cannot create the podman network $NET"
run() {  # run NAME IMAGE-ARGS...: one detached container on the test's network
  local name=$1; shift
  pm run -d --name "$TAG-$name" --label "firl-ct=$TAG" --network "$NET" \
     -e FIRL_DOMAIN="$DOMAIN" -e FIRL_PROFILES=/opt/firl/share/firl/firl_profiles.xml \
     -v "$BIN:/opt/firl/bin:ro" -v "$PROFILES:/opt/firl/share/firl/firl_profiles.xml:ro" \
     -v "$WORK/config:/config:ro" "$@" > /dev/null
}
T_SWARM=$(now)
run learner -v "$WORK/runs:/runs" "$RT_IMG" \
    /opt/firl/bin/firl-learner --config /config/swarm.yaml --out /runs/train || fail "cannot start the learner"
run coordinator -v "$WORK/runs:/runs" "$RT_IMG" \
    /opt/firl/bin/firl-coordinator --config /config/swarm.yaml --mode train --out /runs/train ||
  fail "cannot start the coordinator"
pids=()
for k in $(seq 0 $((N - 1))); do
  run "agent$k" "$RT_IMG" /opt/firl/bin/firl-agent --id auto --config /config/swarm.yaml & pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || fail "cannot start an agent container"; done
START_S=$(since "$T_SWARM")

rc=$(timeout "${FIRL_CT_TIMEOUT:-240}" podman wait "$TAG-coordinator" 2>/dev/null) || rc=timeout
SWARM_S=$(since "$T_SWARM")
# the coordinator shuts the others down; give them a moment to write their last lines
for c in learner $(seq -f 'agent%g' 0 $((N - 1))); do timeout 15 podman wait "$TAG-$c" > /dev/null 2>&1; done
for c in coordinator learner $(seq -f 'agent%g' 0 $((N - 1))); do
  pm logs "$TAG-$c" > "$WORK/logs/$c.log" 2>&1
done
cat "$WORK/logs/coordinator.log"

# --- checks ------------------------------------------------------------------------------------
ok=1
STEPS="$WORK/runs/train/steps.csv"
[[ $rc == 0 ]] || { echo "FAIL: coordinator exit: $rc"; ok=0; }
present=$(grep -c "all $N agents present" "$WORK/logs/coordinator.log")
[[ $present == 1 ]] || { echo "FAIL: the coordinator did not see all $N agents"; ok=0; }
rows=0; held=-1; version=0
if [[ -r $STEPS ]]; then
  rows=$(awk 'NR > 1' "$STEPS" | wc -l)
  held=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "held") c = i; next} {s += $c} END {print s + 0}' "$STEPS")
  version=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "policy_version") c = i; next} $c > m {m = $c} END {print m + 0}' "$STEPS")
fi
[[ $rows == 15 && $held == 0 ]] || { echo "FAIL: steps.csv: $rows rows (want 15), held $held (want 0)"; ok=0; }
# every agent ran the network profile and installed a pushed version newer than the first one
got=""
for k in $(seq 0 $((N - 1))); do
  log="$WORK/logs/agent$k.log"
  grep -q "joined domain $DOMAIN (profile network" "$log" || { echo "FAIL: agent$k did not join with the network profile"; ok=0; }
  first=$(grep -o 'policy version [0-9]* from the weights topic' "$log" | head -n 1 | awk '{print $3}')
  last=$(grep -o 'policy version [0-9]* from the weights topic' "$log" | tail -n 1 | awk '{print $3}')
  got+=" agent$k:${first:-none}..${last:-none}"
  [[ -n $first && $last -gt $first ]] || { echo "FAIL: agent$k got no weight push after its first weights"; ok=0; }
done

echo "[ct] image ($IMG_STATE): $IMG_S s; swarm start: $START_S s; swarm start-to-finish: $SWARM_S s; total: $(since "$T_ALL") s"
echo "[ct] coordinator_exit=$rc rounds=$rows held=$held agents_present=$present max_policy_version=$version"
echo "[ct] weights per agent (first..last version):$got"
if [[ $ok != 1 ]]; then
  for f in learner agent0; do echo "--- $f (tail)"; tail -n 8 "$WORK/logs/$f.log"; done
  echo FAIL; exit 1
fi
echo PASS
