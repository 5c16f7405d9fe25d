#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test with ctest
# (unit tests first, then the multi-process integration and system tests), then the fuzz targets
# (clang + libFuzzer, in ${FIRL_BUILD_DIR:-build}-fuzz) and the unit tests under ASan + UBSan
# (in ${FIRL_BUILD_DIR:-build}-asan). FIRL_SKIP_FUZZ=1 / FIRL_SKIP_SANITIZE=1 skip those two.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
BUILD_DIR="${FIRL_BUILD_DIR:-build}"
# Shared-memory files left by processes killed with SIGKILL in earlier runs.
command -v fastdds >/dev/null && fastdds shm clean >/dev/null 2>&1 || true
ctest --test-dir "$BUILD_DIR" -L unit --output-on-failure -j "$(nproc)"
ctest --test-dir "$BUILD_DIR" -LE unit --output-on-failure -j 1 --timeout 900

JOBS="${FIRL_JOBS:-$(nproc)}"
# Fuzzing: each target of fuzz/ for FIRL_FUZZ_SECONDS (20 s), one at a time; any crash, hang,
# leak or sanitizer report fails.
if [[ "${FIRL_SKIP_FUZZ:-0}" != "1" ]]; then
  FUZZ_DIR="${BUILD_DIR}-fuzz"
  cmake -S . -B "$FUZZ_DIR" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DFIRL_BUILD_FUZZ=ON \
    -DFIRL_BUILD_TESTS=OFF -DFIRL_BUILD_BENCH=OFF -DFIRL_WITH_TORCH=OFF >/dev/null
  cmake --build "$FUZZ_DIR" --target firl_fuzzers -j "$JOBS"
  ctest --test-dir "$FUZZ_DIR" -L fuzz --output-on-failure -j 1
  # Executions per target, from libFuzzer's final statistics.
  awk '/ Testing: /{t=$NF} /stat::number_of_executed_units/{n=$2}
       /stat::average_exec_per_sec/{printf "[fuzz] %s: %d inputs, %d/s\n", t, n, $2}' \
    "$FUZZ_DIR/Testing/Temporary/LastTest.log"
fi
# Unit tests built with AddressSanitizer + UndefinedBehaviorSanitizer (clang), leak checking on.
# libtorch, Fast DDS and the other Debian libraries are not instrumented; they need no
# suppressions or options here.
if [[ "${FIRL_SKIP_SANITIZE:-0}" != "1" ]]; then
  ASAN_DIR="${BUILD_DIR}-asan"
  cmake -S . -B "$ASAN_DIR" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DFIRL_SANITIZE=ON \
    -DFIRL_BUILD_BENCH=OFF >/dev/null
  cmake --build "$ASAN_DIR" --target firl_unit_tests -j "$JOBS"
  UBSAN_OPTIONS=print_stacktrace=1 ctest --test-dir "$ASAN_DIR" -L unit --output-on-failure -j "$(nproc)"
fi
