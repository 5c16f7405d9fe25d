#pragma once
// OpenBLAS under libtorch: which kernels it runs, with how many threads, and how long its idle
// worker threads spin; and choosing them.
//
// OpenBLAS reads OPENBLAS_CORETYPE, OPENBLAS_NUM_THREADS and OPENBLAS_THREAD_TIMEOUT once, when it
// is loaded, before main(). So the learner applies learner.blas_* by setting them and re-executing
// itself. Why they matter here (bench/HISTORY.md, session 11):
// - kernels: OpenBLAS's own choice is not always the fastest for firl's update. On the AVX2-only
//   EPYC VMs of session 11 it picks Zen, and Haswell's kernels update 1.45x faster with 2 threads;
//   on the AVX-512 VMs of session 8 its own Cooperlake beat Haswell by 1.4x.
// - thread timeout: after each call a worker thread spins (sched_yield) for 2^n cycles before it
//   sleeps, n = 28 by default (~0.1 s). An update every round keeps it spinning all the time, on a
//   core the agents' processes need: a third of bench_learner's CPU was sched_yield.
#include <map>
#include <string>

namespace firl::config {
struct LearnerConfig;
}

namespace firl::learner {

// The OPENBLAS_CORETYPE that `setting` (learner.blas_kernels) asks for on this CPU, or "" for
// OpenBLAS's own choice. auto: "Haswell" on a CPU with AVX2 and FMA but no AVX-512, else "";
// openblas: ""; anything else is a core name, returned as given.
std::string wanted_blas_kernels(const std::string& setting);

// The environment variables that apply learner.blas_kernels, blas_threads and blas_thread_timeout
// to a process started with this process's environment: each OPENBLAS_* the environment does not
// set already, plus FIRL_BLAS_SET, which says what was set and why (for blas_description). Empty
// when there is nothing to set. `firl launch` starts the learner with them, so that it needs no
// re-exec: a learner that joined later, after its re-exec, left its weights writer unmatched
// with the recorder under DDS-Security in 3 of 8 runs of Security.LaunchTrainsASecureSwarm.
std::map<std::string, std::string> blas_environment(const config::LearnerConfig& learner);

// Applies learner.blas_kernels, blas_threads and blas_thread_timeout to this process. Each one
// whose variable is already in the environment stays as the environment says; each other one is
// set (FIRL_BLAS_SET says which, for blas_description). If any was set, the process is replaced by
// its own binary (the path /proc/self/exe links to) with `argv`: same pid and name, so a
// supervisor keeps tracking it. Returns when nothing
// needed setting, or when that exec failed, with the reason in `error`.
void apply_blas_settings(const config::LearnerConfig& learner, char** argv, std::string* error);

// The BLAS under libtorch, for logs: "OpenBLAS, Haswell kernels, 2 threads (OPENBLAS_CORETYPE=Haswell
// from learner.blas_kernels auto: AVX2, no AVX-512; OPENBLAS_THREAD_TIMEOUT=4 from learner...)".
// Names the kernels OpenBLAS actually runs, which differ from OPENBLAS_CORETYPE when OpenBLAS does
// not know that name.
std::string blas_description();

}  // namespace firl::learner
