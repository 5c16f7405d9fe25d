// Helpers for multi-process tests: paths of the built executables, a run folder per test, and
// reading what processes wrote. Every test picks its own DDS domain id (FIRL_DOMAIN) so tests
// can run in parallel; processes are started with launch::Child and stopped by pid.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "launch/process.hpp"

namespace firl::testing {

inline std::string bin(const std::string& name) { return std::string(FIRL_BIN_DIR) + "/" + name; }
inline std::string tests_bin(const std::string& name) { return launch::self_dir() + "/" + name; }
inline std::string source(const std::string& rel) { return std::string(FIRL_SOURCE_DIR) + "/" + rel; }

// A fresh folder under the build tree for one test's logs and outputs.
inline std::string run_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path p = fs::path(launch::self_dir()) / "runs" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline size_t count_lines_with(const std::string& text, const std::string& needle) {
  size_t n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find(needle) != std::string::npos) ++n;
  return n;
}

// Polls `pred` until true or the timeout passes.
template <class Pred>
bool eventually(Pred pred, std::chrono::duration<double> timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return pred();
}

}  // namespace firl::testing
