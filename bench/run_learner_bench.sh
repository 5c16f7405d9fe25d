#!/usr/bin/env bash
# Runs bench_learner for torch threads {1,2} x OPENBLAS_NUM_THREADS {1,2}, with and without the
# target cache, and the Python peers, in one go; prints one table with updates/s and the ratio to
# the dense Python peer (torch 1 thread, OpenBLAS 2 threads, its best configuration).
# Usage: bench/run_learner_bench.sh [BUILD_DIR]   (default: build-policy next to this folder)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../build-policy}"
bin="$build/bin/bench_learner"
peers=/work/shared/peers
py=/usr/bin/python3
[ -x "$bin" ] || { echo "missing $bin (build target bench_learner)" >&2; exit 1; }

rate() { sed -n 's/.*: \([0-9.]*\) updates\/s.*/\1/p' | head -1; }

declare -a names rates
run() {  # name, command...
  local name="$1"; shift
  local out; out="$("$@" 2>/dev/null)"
  echo "  $out" >&2
  names+=("$name"); rates+=("$(echo "$out" | rate)")
}

echo "running (each line is one process)..." >&2
dense=""
for blas in 1 2; do
  for tt in 1 2; do
    out="$(OPENBLAS_NUM_THREADS=$blas $py $peers/pytorch_dqn_dense.py $tt 2>/dev/null)"; echo "  $out" >&2
    names+=("python dense       torch=$tt blas=$blas"); rates+=("$(echo "$out" | rate)")
    if [ "$tt" = 1 ] && [ "$blas" = 2 ]; then dense="${rates[-1]}"; fi
  done
done
out="$(OPENBLAS_NUM_THREADS=2 $py $peers/pytorch_dqn_edgelist.py 1 60 2>/dev/null)"; echo "  $out" >&2
names+=("python edgelist    torch=1 blas=2"); rates+=("$(echo "$out" | rate)")
for blas in 1 2; do
  for tt in 1 2; do
    run "C++ dense+cache    torch=$tt blas=$blas" env OPENBLAS_NUM_THREADS=$blas "$bin" --torch-threads $tt
    run "C++ dense no cache torch=$tt blas=$blas" env OPENBLAS_NUM_THREADS=$blas "$bin" --torch-threads $tt --no-cache
  done
done

printf '\n%-38s %12s %14s\n' "configuration" "updates/s" "x dense peer"
for i in "${!names[@]}"; do
  r="${rates[$i]:-nan}"
  printf '%-38s %12s %14s\n' "${names[$i]}" "$r" "$(awk -v a="$r" -v b="$dense" 'BEGIN{ if (b>0 && a>0) printf "%.2f", a/b; else print "-" }')"
done
echo "(x dense peer: relative to python dense torch=1 blas=2 = $dense updates/s, measured in this run)"
