#pragma once
// When a best-effort round message is sent again (idl/profiles/firl_profiles.xml).
// - An agent re-sends its newest export until its next round begins (agent/agent_node.cpp): first
//   after twice the median of its last kWindow round periods (at least 100 ms), then at doubling
//   intervals up to kMaxGrowth times the first (and 1.6 s). A sample lost on the way (a full
//   socket buffer) costs a neighbour about two rounds, and a round that ends in time re-sends
//   nothing. With a fixed first interval of 100 ms, every round of a swarm slower than 10
//   rounds/s re-sent every export (N = 100 on 2 cores: 0.5 re-sends per agent and round, 8 of 19
//   exports heard per round).
// - The coordinator sends a round's perception again to each agent whose decision has not come
//   (coordinator/swarm_link.cpp), and an agent that has decided that round answers with its
//   decision again: first after twice the median, over the last kWindow rounds, of the time to
//   the last decision that came before the round's first repair (at least 20 ms), then doubling
//   as the agents' re-sends do. Not the round period: a round that waits for a repair is long,
//   and a repair timed by it came ever later (9 agents, 30 % loss, perceptions best-effort then:
//   2.6 s rounds against 0.25 s reliable). Nor the median agent's decision: at N = 100 that
//   re-sent 12 perceptions a round.
// - Loss must not lengthen the agents' re-sends: a period in which the agent re-sent counts as
//   at most half the first interval, which it so leaves where it is. Under heavy loss nearly
//   every round waits for a re-send. Counted in full, those periods doubled the first interval
//   round after round; counted as at most the median (session 22), they froze it where a slow
//   first round had put it (round 0 under loss waits seconds for discovery's repairs): at 30 %
//   loss of perceptions, exports and decisions, the agents' first re-sends came at the 1.6 s
//   maximum, and netns_lossy's 40 patient rounds took 211 s. Now the first re-send stays at its
//   minimum and they take 34 s (9 s of them round 0), and later waits grow at most kMaxGrowth-
//   fold: at 30 % loss some export of a round is lost three times in a row more often than not,
//   and with doubling to 1.6 s each such round took 1.4 s.
//   What this costs: a swarm slower than 100 ms a round from its first round cannot tell its
//   slowness from loss, and keeps re-sending each export once or twice a round. One that slows
//   down gradually still moves the median: its periods without a re-send count in full.
// - The coordinator's times count in full: a slower swarm's last decisions before the first
//   repair come just before it, and push it later until it comes after them. Capped like the
//   agents' (tried), the first repair stayed at 20 ms at N = 200 and every round sent ~70
//   perceptions again. Under loss the decisions that the agents' re-sends delay come after their
//   first re-send (100 ms at least), and so after the coordinator's first repair as long as that
//   is shorter: with 9 agents the patient run is as fast either way. Where a swarm's own pace
//   brings the coordinator's first repair near 100 ms (N = 200 on 2 cores), heavy loss may still
//   push it later; not measured.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace firl::agent {

class ResendSchedule {
 public:
  static constexpr int kMinMs = 100;  // an agent's exports
  static constexpr int kMaxMs = 1600;
  static constexpr size_t kWindow = 16;
  static constexpr int kMaxGrowth = 4;  // later intervals: at most this many times the first

  explicit ResendSchedule(int min_ms = kMinMs, int max_ms = kMaxMs) : min_ms_(min_ms), max_ms_(max_ms) {}

  // A round began at `now_ms` (any monotonic clock, in ms). Only the period between consecutive
  // rounds of one episode counts: an episode start, or a round skipped, starts over.
  void round_started(uint32_t episode, uint32_t round, double now_ms) {
    if (have_last_ && episode == last_episode_ && round == last_round_ + 1) add(now_ms - last_ms_, resent_);
    resent_ = false;
    have_last_ = true;
    last_episode_ = episode;
    last_round_ = round;
    last_ms_ = now_ms;
  }
  // A duration to time the re-sends by (instead of round periods), in ms. One that waited for a
  // re-send (`repaired`) counts as at most half the first interval, which it then leaves where it
  // is: it measures the re-sends' pace as much as the swarm's.
  void add(double ms, bool repaired = false) {
    if (repaired) ms = std::min(ms, first_ms() / 2.0);
    if (samples_.size() == kWindow) samples_.erase(samples_.begin());
    samples_.push_back(ms);
  }
  // The wait before the first re-send.
  int first_ms() const {
    if (samples_.empty()) return min_ms_;
    return std::clamp(static_cast<int>(2 * median_ms()), min_ms_, max_ms_);
  }
  // The median of the last kWindow periods (or durations given), ms; 0 before the first.
  double median_ms() const {
    if (samples_.empty()) return 0.0;
    std::vector<double> v = samples_;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
  // The agent re-sent during the round under way.
  void resent() { resent_ = true; }
  // The wait after a re-send that waited `previous_ms`: twice that, up to kMaxGrowth times the
  // first interval and the maximum.
  int next_ms(int previous_ms) const { return std::min({2 * previous_ms, kMaxGrowth * first_ms(), max_ms_}); }

 private:
  int min_ms_, max_ms_;
  std::vector<double> samples_;  // newest last
  bool have_last_ = false;
  bool resent_ = false;
  uint32_t last_episode_ = 0, last_round_ = 0;
  double last_ms_ = 0;
};

}  // namespace firl::agent
