// firl-agent's process around the pure AgentCore: DDS in and out, the round protocol, weights
// swaps between rounds, id assignment (--id auto) and the heartbeat.
//
// Synchronous mode (training, evaluation, tests), per round: take this agent's perception,
// publish the export, wait for the neighbours' exports of the same round up to
// agent.export_deadline_ms (deterministic training: up to kDeterministicWaitS, so that a loaded
// machine cannot change the run), wait (deterministic training) for the policy version the
// perception asks for, decide, publish the decision. Asynchronous mode (deployment): every
// agent.async_period_s, run a round on the newest perception and the latest exports at hand.
//
// The coordinator may die and another start at any time: the agent keeps blocking on its DDS
// waits meanwhile (no busy loop), and the new coordinator's first episode start (a new run,
// Control::run) makes it start that episode afresh, whatever its number.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "config/config.hpp"

namespace firl::agent {

struct NodeOptions {
  config::Config config;
  int64_t id = -1;              // -1: ask the coordinator for a free id (--id auto)
  bool asynchronous = false;
  std::string policy_file;      // optional safetensors policy loaded at start
  double id_timeout_s = 30.0;   // --id auto: give up after this long without an answer
};

class AgentNode {
 public:
  explicit AgentNode(NodeOptions opt);
  ~AgentNode();
  // Runs until stop() or a shutdown control message. Returns the process exit code.
  int run();
  void stop();
  // run() ended on the coordinator's shutdown (not on stop()), over transports without shared
  // memory: the process may leave without Fast DDS's teardown (agent/main.cpp says why). With
  // shared memory the teardown stays: it removes the process's segment files.
  bool may_skip_teardown() const;
  // Before leaving without the teardown: unlinks the data-sharing segments of its endpoints,
  // which the teardown would have removed (dds::Participant::remove_data_sharing_files).
  void remove_data_sharing_files() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::agent
