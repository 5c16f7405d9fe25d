// Helpers for multi-process tests: paths of the built executables, a run folder per test, and
// reading what processes wrote. Every test picks its own DDS domain id (FIRL_DOMAIN) so tests
// can run in parallel; processes are started with launch::Child and stopped by pid.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <vector>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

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

// Child pids of `parent` (from /proc), to find the processes firl launch started.
inline std::set<pid_t> children_of(pid_t parent) {
  std::set<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream st(e.path() / "stat");
    std::string line;
    if (!std::getline(st, line)) continue;
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state;
    pid_t ppid;
    rest >> state >> ppid;
    if (ppid == parent && state != 'Z') out.insert(static_cast<pid_t>(std::stol(name)));
  }
  return out;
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

using Env = std::map<std::string, std::string>;
using Rows = std::vector<std::vector<std::string>>;

// A CSV file as rows of fields (header included). Empty when the file is missing.
inline Rows read_csv(const std::string& path) {
  Rows rows;
  std::istringstream in(slurp(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

inline size_t column(const Rows& rows, const std::string& name) {
  for (size_t i = 0; !rows.empty() && i < rows[0].size(); ++i)
    if (rows[0][i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// A config file of the integration tests.
inline std::string config(const std::string& name) { return source("tests/integration/configs/" + name); }

// Polls `pred` every `every` until true or the timeout passes.
template <class Pred>
bool eventually(Pred pred, std::chrono::duration<double> timeout,
                std::chrono::milliseconds every = std::chrono::milliseconds(50)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(every);
  }
  return pred();
}

}  // namespace firl::testing
