#!/usr/bin/env bash
# Installs the Debian 12 packages firl needs, only those that are missing.
# Idempotent: when everything is present it returns at once without touching apt.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build pkg-config
  clang libclang-rt-14-dev llvm  # fuzz + sanitizer builds: libFuzzer, ASan/UBSan runtimes, llvm-symbolizer
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libtorch-dev libopenblas0-pthread
  libeigen3-dev libyaml-cpp-dev
  googletest libgtest-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  libzstd-dev liblz4-dev
  libssl-dev openssl
  gnuplot-nox librsvg2-bin procps iproute2 python3
  valgrind  # bench/agent_instructions.py: one agent's instructions per round under callgrind
  libcpp-httplib-dev
  chromium
  podman runc debootstrap podman-compose
)
# Optional extras for the peers benchmark (Python PyTorch peers).
if [[ "${FIRL_WITH_PY_PEERS:-0}" == "1" ]]; then PKGS+=(python3-torch); fi

# Node.js (with npm) runs the independent MCAP reader and the browser test; install Debian's only
# when no node is on the machine (the machine image may carry its own Node.js with npm).
if ! command -v node >/dev/null 2>&1; then PKGS+=(nodejs npm); fi

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi
echo "[install] missing packages: ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
