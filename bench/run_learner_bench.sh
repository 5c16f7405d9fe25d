#!/usr/bin/env bash
# DQN updates/s of firl's learner beside the Python PyTorch peers of ../shared/peers, in one run:
# the peers (dense batched, torch threads {1,2} x OPENBLAS_NUM_THREADS {1,2}; edge-list) and
# bench_learner (torch threads {1,2} x OpenBLAS {1,2}, with and without the target cache).
# Every row runs OpenBLAS's kernels that firl-learner picks (learner.blas_kernels auto, or the
# environment's OPENBLAS_CORETYPE); when those are not OpenBLAS's own choice for this CPU, the best
# configurations also run with OpenBLAS's own kernels (rows marked 'own').
# Every row runs the learner's thread timeout (OPENBLAS_THREAD_TIMEOUT 4), peers alike, but the
# rows marked timeout=28 (OpenBLAS's default: idle workers spin ~0.1 s).
# Every configuration runs REPEATS times (default 3), interleaved, so that a burst of load hits
# all of them alike; the table gives each one's median and the ratio of medians to the dense peer
# in its best configuration measured in this run.
# Usage: bench/run_learner_bench.sh [BUILD_DIR] [REPEATS]   (default: build next to this folder, 3)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../build}"
repeats="${2:-${FIRL_BENCH_REPEATS:-3}}"
bin="$build/bin/bench_learner"
peers="${FIRL_PEERS:-$here/../../shared/peers}"
py=/usr/bin/python3
[ -x "$bin" ] || { echo "missing $bin (configure with -DFIRL_BUILD_BENCH=ON, build target bench_learner)" >&2; exit 1; }
[ -f "$peers/pytorch_dqn_dense.py" ] || { echo "missing the Python peers in $peers (set FIRL_PEERS)" >&2; exit 1; }
"$py" -c "import torch" 2>/dev/null || {
  echo "$py cannot import torch: the peers need Debian's python3-torch (FIRL_WITH_PY_PEERS=1 scripts/install_deps.sh)" >&2
  exit 1
}

# The kernels: firl's (auto, or the environment's) and OpenBLAS's own choice for this CPU.
kern="$("$bin" --print-kernels)"
own_kern="$(env -u OPENBLAS_CORETYPE OPENBLAS_NUM_THREADS=1 "$bin" --kernels openblas --iters 1 2>/dev/null |
  sed -n 's/.*(OpenBLAS, \([A-Za-z0-9]*\) kernels.*/\1/p')"
# Every row runs with the learner's thread timeout (learner.blas_thread_timeout, 4) unless marked.
timeout="${OPENBLAS_THREAD_TIMEOUT:-4}"
pin="OPENBLAS_THREAD_TIMEOUT=$timeout"
[[ "$kern" != own ]] && pin="$pin OPENBLAS_CORETYPE=$kern"
own="env -u OPENBLAS_CORETYPE OPENBLAS_THREAD_TIMEOUT=$timeout"

names=() cmds=()
add() { names+=("$1"); cmds+=("$2"); }
for blas in 1 2; do
  for tt in 1 2; do
    add "python dense       torch=$tt blas=$blas" "$pin OPENBLAS_NUM_THREADS=$blas $py $peers/pytorch_dqn_dense.py $tt"
  done
done
add "python edgelist    torch=1 blas=2" "$pin OPENBLAS_NUM_THREADS=2 $py $peers/pytorch_dqn_edgelist.py 1 60"
for blas in 1 2; do
  for tt in 1 2; do
    add "C++ dense+cache    torch=$tt blas=$blas" "$pin OPENBLAS_NUM_THREADS=$blas $bin --torch-threads $tt"
    add "C++ dense no cache torch=$tt blas=$blas" "$pin OPENBLAS_NUM_THREADS=$blas $bin --torch-threads $tt --no-cache"
  done
done
# OpenBLAS's own thread timeout (2^28 cycles of spinning), for the best configurations.
if [[ "$timeout" != 28 ]]; then
  add "python dense       torch=1 blas=2 timeout=28" "${pin/OPENBLAS_THREAD_TIMEOUT=$timeout/OPENBLAS_THREAD_TIMEOUT=28} OPENBLAS_NUM_THREADS=2 $py $peers/pytorch_dqn_dense.py 1"
  add "C++ dense+cache    torch=1 blas=2 timeout=28" "${pin/OPENBLAS_THREAD_TIMEOUT=$timeout/OPENBLAS_THREAD_TIMEOUT=28} OPENBLAS_NUM_THREADS=2 $bin --torch-threads 1"
fi
# The best configurations with OpenBLAS's own choice, peers and firl alike, when it differs.
if [[ "$kern" != own && "${kern,,}" != "${own_kern,,}" ]]; then
  for tt in 1 2; do
    add "python dense       torch=$tt blas=1 own" "$own OPENBLAS_NUM_THREADS=1 $py $peers/pytorch_dqn_dense.py $tt"
  done
  add "python dense       torch=1 blas=2 own" "$own OPENBLAS_NUM_THREADS=2 $py $peers/pytorch_dqn_dense.py 1"
  for blas in 1 2; do
    add "C++ dense+cache    torch=1 blas=$blas own" "$own OPENBLAS_NUM_THREADS=$blas $bin --torch-threads 1 --kernels openblas"
  done
fi

declare -A samples
echo "running ${#names[@]} configurations x $repeats, interleaved (load at start: $(cut -d' ' -f1-3 /proc/loadavg))..." >&2
for ((r = 1; r <= repeats; ++r)); do
  for i in "${!names[@]}"; do
    out="$(bash -c "${cmds[$i]}" 2>/dev/null || true)"
    rate="$(echo "$out" | sed -n 's/.*: \([0-9.]*\) updates\/s.*/\1/p' | head -1)"
    echo "  [$r/$repeats] ${names[$i]}: ${rate:-failed}" >&2
    samples[$i]="${samples[$i]:-} ${rate:-nan}"
  done
done
median() { tr ' ' '\n' | grep -v -e '^$' -e nan | sort -g | awk '{a[NR]=$1} END{ if (NR==0) print "nan"; else if (NR%2) print a[(NR+1)/2]; else printf "%.1f\n", (a[NR/2]+a[NR/2+1])/2 }'; }
declare -a med
dense=0 dense_name=""
for i in "${!names[@]}"; do
  med[$i]="$(echo "${samples[$i]}" | median)"
  if [[ "${names[$i]}" == "python dense"* ]] && awk -v a="${med[$i]}" -v b="$dense" 'BEGIN{exit !(a+0>b+0)}'; then
    dense="${med[$i]}" dense_name="${names[$i]}"
  fi
done
printf '\n%-38s %10s %22s %13s\n' "configuration" "median/s" "runs (updates/s)" "x dense peer"
for i in "${!names[@]}"; do
  printf '%-38s %10s %22s %13s\n' "${names[$i]}" "${med[$i]}" "$(echo ${samples[$i]} | tr ' ' '/')" \
    "$(awk -v a="${med[$i]}" -v b="$dense" 'BEGIN{ if (b>0 && a>0) printf "%.2f", a/b; else print "-" }')"
done
echo "(x dense peer: ratio of medians to the best dense peer, $dense_name = $dense updates/s, in this run;"
echo " batch 32 graphs x 25 nodes, hidden 256; $(nproc) cores; load at end: $(cut -d' ' -f1-3 /proc/loadavg))"
if [[ "$kern" == own ]]; then
  echo "(OpenBLAS thread timeout 2^$timeout cycles but in rows marked timeout=28; kernels: its own choice for this CPU, $own_kern)"
else
  src="learner.blas_kernels auto"
  [[ -n "${OPENBLAS_CORETYPE:-}" ]] && src="OPENBLAS_CORETYPE in the environment"
  echo "(OpenBLAS thread timeout 2^$timeout cycles but in rows marked timeout=28; kernels: $kern, from $src;"
  echo " rows ending in 'own': OpenBLAS's own choice for this CPU, $own_kern)"
fi
