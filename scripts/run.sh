#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, trains a FIRL swarm of separate
# processes on the default scenario, evaluates it (and the field-following baseline) on the three
# test scenarios, and writes the report and plots into runs/main (or $1).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
OUT="${1:-runs/main}"
BIN="${FIRL_BUILD_DIR:-build}/bin"
mkdir -p "$OUT"
"$BIN/firl" train --config launch/firl.yaml --out "$OUT/train" --method firl --mode processes
"$BIN/firl" eval --policy "$OUT/train/policy.safetensors" --policy field-following \
  --scenario zone-fixed --scenario two-zones --scenario moving --runs 64 --out "$OUT/eval"
echo
echo "Report: $OUT/eval/summary.md (plots in $OUT/eval/, training curves in $OUT/train/)"
