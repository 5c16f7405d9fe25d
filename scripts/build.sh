#!/usr/bin/env bash
# Configures (once) and builds firl into ./build (Release). Extra arguments go to CMake's configure
# step, e.g. -DFIRL_WITH_TORCH=OFF for the agent-only build.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${FIRL_BUILD_DIR:-build}"
JOBS="${FIRL_JOBS:-$(nproc)}"
if [[ ! -f "$BUILD_DIR/build.ninja" || $# -gt 0 ]]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
fi
cmake --build "$BUILD_DIR" -j "$JOBS"
