// The world coordinator process: runs episodes of synchronous rounds (perceive, collect decisions
// with a deadline, step the world, measure, publish the graph step), drives the learner handshake
// in deterministic training, and writes per-step and per-episode metrics into the run folder.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "config/config.hpp"
#include "dds/participant.hpp"

namespace firl::coordinator {

struct Options {
  std::string config_path;          // the config used (already loaded into `config`)
  config::Config config;
  bool train = true;                // train: epsilon schedule, graph steps to the learner
  bool expect_learner = true;       // train: wait for the learner before the first round
  std::string policy_file;          // eval: safetensors policy the agents get (over DDS or in-process)
  std::string out_dir;              // metrics CSVs go here (nothing written when empty)
  uint32_t first_episode = 0;       // episode index of the first episode (seeds differ per index)
  bool quiet = false;               // no per-episode progress lines
  bool trace = false;               // write trace.csv: every agent's position, field and action per round
  bool resume = false;              // continue out_dir: play only episodes its episodes.csv lacks
  bool wait_recorder = false;       // agent processes: round 0 waits for a recorder's kRecorderReady
};

class CoordinatorApp {
 public:
  explicit CoordinatorApp(Options opt);
  ~CoordinatorApp();
  // Runs all episodes. Returns 0 on success; throws on errors that stop the run.
  int run();
  // Asks run() to stop after the current round (signal handlers call this).
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::coordinator
