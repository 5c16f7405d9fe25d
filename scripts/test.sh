#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test with ctest
# (unit tests first, then the multi-process integration and system tests).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
BUILD_DIR="${FIRL_BUILD_DIR:-build}"
# Shared-memory files left by processes killed with SIGKILL in earlier runs.
command -v fastdds >/dev/null && fastdds shm clean >/dev/null 2>&1 || true
ctest --test-dir "$BUILD_DIR" -L unit --output-on-failure -j "$(nproc)"
ctest --test-dir "$BUILD_DIR" -LE unit --output-on-failure -j 1 --timeout 900
