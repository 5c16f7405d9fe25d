#pragma once
// When an agent re-sends its export (agent/agent_node.cpp). Exports are best-effort
// (idl/profiles/firl_profiles.xml): an agent re-sends its newest export until its next round
// begins, first after twice the median of its last kWindow round periods (at least kMinMs) and
// then at doubling intervals up to kMaxMs. A sample lost on the way (a full socket buffer) costs
// a neighbour about two rounds, and a round that ends in time re-sends nothing. With a fixed first
// interval of 100 ms, every round of a swarm slower than 10 rounds/s re-sent every export
// (N = 100 on 2 cores: 0.5 re-sends per agent and round, 8 of 19 exports heard per round).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace firl::agent {

class ExportResend {
 public:
  static constexpr int kMinMs = 100;
  static constexpr int kMaxMs = 1600;
  static constexpr size_t kWindow = 16;

  // A round began at `now_ms` (any monotonic clock, in ms). Only the period between consecutive
  // rounds of one episode counts: an episode start, or a round skipped, starts over.
  void round_started(uint32_t episode, uint32_t round, double now_ms) {
    if (have_last_ && episode == last_episode_ && round == last_round_ + 1) {
      if (periods_.size() == kWindow) periods_.erase(periods_.begin());
      periods_.push_back(now_ms - last_ms_);
    }
    have_last_ = true;
    last_episode_ = episode;
    last_round_ = round;
    last_ms_ = now_ms;
  }
  // The wait before the first re-send of this round's export.
  int first_ms() const {
    if (periods_.empty()) return kMinMs;
    std::vector<double> v = periods_;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return std::clamp(static_cast<int>(2 * v[v.size() / 2]), kMinMs, kMaxMs);
  }
  // The wait after a re-send that waited `previous_ms`.
  static int next_ms(int previous_ms) { return std::min(2 * previous_ms, kMaxMs); }

 private:
  std::vector<double> periods_;  // newest last
  bool have_last_ = false;
  uint32_t last_episode_ = 0, last_round_ = 0;
  double last_ms_ = 0;
};

}  // namespace firl::agent
