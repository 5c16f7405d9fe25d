#include "learner/blas.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "config/config.hpp"

namespace firl::learner {
namespace {

bool in_environment(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != 0;
}

}  // namespace

std::string wanted_blas_kernels(const std::string& setting) {
  if (setting == "openblas") return "";
  if (setting != "auto") return setting;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return "";
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return "Haswell";
  return "";
}

std::map<std::string, std::string> blas_environment(const config::LearnerConfig& l) {
  struct Setting {
    const char* variable;
    std::string value;  // empty: OpenBLAS's own default
    std::string why;
  };
  const std::vector<Setting> wanted = {
      {"OPENBLAS_CORETYPE", wanted_blas_kernels(l.blas_kernels),
       l.blas_kernels == "auto" ? "learner.blas_kernels auto: AVX2, no AVX-512" : "learner.blas_kernels"},
      {"OPENBLAS_NUM_THREADS", l.blas_threads > 0 ? std::to_string(l.blas_threads) : "", "learner.blas_threads"},
      {"OPENBLAS_THREAD_TIMEOUT", l.blas_thread_timeout > 0 ? std::to_string(l.blas_thread_timeout) : "",
       "learner.blas_thread_timeout"}};
  std::map<std::string, std::string> env;
  std::string set;  // "OPENBLAS_CORETYPE=Haswell from ...; ..."
  for (const Setting& s : wanted) {
    if (s.value.empty() || in_environment(s.variable)) continue;
    env[s.variable] = s.value;
    set += (set.empty() ? "" : "; ") + std::string(s.variable) + "=" + s.value + " from " + s.why;
  }
  if (!set.empty()) env["FIRL_BLAS_SET"] = set;
  return env;
}

void apply_blas_settings(const config::LearnerConfig& l, char** argv, std::string* error) {
  const std::map<std::string, std::string> env = blas_environment(l);
  if (env.empty()) return;
  for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
  // The binary's own path, not /proc/self/exe: the process keeps its name (ps, top, pgrep).
  char path[4096];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof path - 1);
  int err = ENAMETOOLONG;
  if (n > 0 && static_cast<size_t>(n) < sizeof path - 1) {
    path[n] = 0;
    ::execv(path, argv);
    err = errno;
  } else if (n < 0) {
    err = errno;
  }
  // Still the OpenBLAS of before: the environment says so again, for the log and any child.
  for (const auto& [k, v] : env) ::unsetenv(k.c_str());
  if (error != nullptr)
    *error = "could not re-execute this program (/proc/self/exe) to apply " + env.at("FIRL_BLAS_SET") + " (" +
             std::strerror(err) + "): OpenBLAS keeps the settings it started with";
}

std::string blas_description() {
  using CoreName = char* (*)();
  using Threads = int (*)();
  auto core = reinterpret_cast<CoreName>(::dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  auto threads = reinterpret_cast<Threads>(::dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (core == nullptr) return "a BLAS other than OpenBLAS";
  std::string s = std::string("OpenBLAS, ") + core() + " kernels";
  if (threads != nullptr) s += ", " + std::to_string(threads()) + " threads";
  std::string from_env;  // the variables the environment set, not firl
  const char* ours = std::getenv("FIRL_BLAS_SET");
  for (const char* v : {"OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OPENBLAS_THREAD_TIMEOUT"}) {
    if (!in_environment(v)) continue;
    const std::string assignment = std::string(v) + "=" + std::getenv(v);
    if (ours != nullptr && std::strstr(ours, (assignment + " from").c_str()) != nullptr) continue;
    from_env += (from_env.empty() ? "" : ", ") + assignment;
  }
  std::string why;
  if (ours != nullptr && *ours != 0) why = ours;
  if (!from_env.empty()) why += (why.empty() ? "" : "; ") + from_env + " from the environment";
  if (!in_environment("OPENBLAS_CORETYPE")) why += (why.empty() ? "" : "; ") + std::string("OpenBLAS's own kernels");
  return s + " (" + why + ")";
}

}  // namespace firl::learner
