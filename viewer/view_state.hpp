// What `firl view` knows about the swarm, built only from the messages on the swarm's topics
// (no DDS here: the DDS side feeds it, tests feed it by hand) and from the run's configuration.
//
// Per round it keeps each agent's latest export (position, zeta, source flag, G's vector theta),
// decision (action, policy version) and perception (the radio neighbourhood the coordinator
// gave it), and the coordinator's graph step when one is published (train mode with a learned
// policy only). snapshot() turns that into the JSON frame the page draws.
//
// The phenomenon: no topic carries it. The world is deterministic given (config, seed,
// episode) (coordinator/world.hpp), and the coordinator's episode-start control carries the
// seed, so the viewer rebuilds the phenomena with world::reset() and moves them by velocity * dt
// per round. It checks the rebuild against the agents' round-0 exports (the same reset places
// the agents): "verified" when every round-0 position seen matches, "mismatch" when one does
// not (the viewer's config differs from the coordinator's), "unverified" before any round 0.
// Coverage is the coordinator's (graph step) when published, else the viewer's own measure on
// the rebuilt phenomena and the exported positions; rewards likewise (world::reward_terms on
// the exported zeta and the neighbourhood). The JSON says which source each figure came from.
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "coordinator/coverage.hpp"
#include "coordinator/world.hpp"
#include "protocol/messages.hpp"

namespace firl::viewer {

class ViewState {
 public:
  // Throws std::invalid_argument when the config's world is invalid (world::Model).
  explicit ViewState(const config::Config& cfg);

  // Thread-safe: called from DDS listener threads.
  void on_export(const Export& m);
  void on_decision(const Decision& m);
  void on_perception(const Perception& m);
  void on_graph_step(const GraphStep& m);
  void on_control(const Control& m);
  void on_status(const Status& m);

  // Bumps whenever something that changes the frame arrives.
  uint64_t version() const;
  // The frame (see viewer/README.md for its fields). Thread-safe.
  nlohmann::json snapshot();

  uint32_t expected_agents() const { return model_.num_agents(); }

 private:
  struct Agent {
    bool has_export = false;
    Export ex;
    bool has_decision = false;
    Decision dec;
    std::vector<Perception> per;  // the latest few rounds' perceptions (the next round's often
                                  // arrives before this round's export)
  };
  // Switches to `episode` when it is newer than the current one (or a restart: round <= 1).
  // Returns false when the message belongs to an older episode and must be ignored.
  bool follow_episode(uint32_t episode, uint32_t round);
  void reset_episode(uint32_t episode);
  void touch();

  const config::Config cfg_;
  const world::Model model_;
  world::CoverageRaster raster_;

  mutable std::mutex mu_;
  uint64_t version_ = 0;
  bool have_episode_ = false;
  uint32_t episode_ = 0;
  uint32_t round_ = 0;
  uint64_t seed_ = 0;
  std::string seed_source_ = "config";
  RunMode mode_ = RunMode::kTrain;
  bool have_mode_ = false;
  std::vector<Agent> agents_;
  std::vector<int> round0_match_;  // per agent: -1 unknown, 0 mismatch, 1 match
  std::optional<GraphStep> graph_;
  std::optional<Status> learner_;
  std::map<std::string, uint64_t> counts_;
  uint64_t ignored_ = 0;
  std::chrono::steady_clock::time_point last_msg_{};
  bool any_msg_ = false;
};

}  // namespace firl::viewer
