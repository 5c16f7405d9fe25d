#pragma once
// When an endpoint that should have matched and has not is made again.
//
// A discovery server that many participants join at once (N = 200 agents starting together on 2
// cores) can drop an endpoint's announcement: Fast DDS 2.9's server logs "Reader ... has no
// associated participant. Skipping" when the endpoint came before its participant's. Session 16
// saw agents whose export readers of some neighbours never matched while their others did, and
// session 17 agents that never reported (bench/HISTORY.md). Made again, an endpoint is announced
// afresh, under a new GUID, to a server that knows its participant by then.
//
// An endpoint is made again once it has gone unmatched for `first_s` (since it was made, or since
// it lost its last match), then at doubling intervals up to `max_s`: a peer that is really absent
// (a coordinator not started yet, a neighbour that died) costs one announcement now and then.
// The first wait must be well past what a healthy discovery takes: remade too early, the
// endpoints of a swarm still discovering add to the server's load (session 18: at 10 s, 200
// agents never linked, 2 runs of 2). Only with the discovery-server profile: simple discovery
// announces every endpoint to every participant itself.
#include <algorithm>
#include <chrono>

namespace firl::dds {

// Seconds on a monotonic clock, for due().
inline double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class Rematch {
 public:
  static constexpr double kFirstS = 30.0;  // config::DdsConfig::rematch_after_s
  static constexpr double kMaxS = 64.0;

  // first_s 0: never due.
  explicit Rematch(double first_s = kFirstS, double max_s = kMaxS) : first_s_(first_s), max_s_(max_s), wait_s_(first_s) {}

  // Whether the endpoint is matched now, at `now_s` (any monotonic clock, in seconds). True: make
  // it again now; the next wait is twice as long (up to max_s) unless it matches in between.
  bool due(bool matched, double now_s) {
    if (first_s_ <= 0) return false;
    if (matched) {
      unmatched_ = false;
      ever_matched_ = true;
      wait_s_ = first_s_;
      return false;
    }
    if (!unmatched_) {
      unmatched_ = true;
      since_ = now_s;
      return false;
    }
    if (now_s - since_ < wait_s_) return false;
    since_ = now_s;
    wait_s_ = std::min(2 * wait_s_, max_s_);
    ++remakes_;
    return true;
  }
  // Whether making an endpoint that never matched again did not help: due() has said so twice,
  // or once and it has gone `grace_s` unmatched since. A Fast DDS 2.9 discovery server can keep a
  // participant's entry broken so (Fast-DDS#5780): its remade endpoints are announced to the
  // same entry, and only a new participant is heard. One that matched once and lost its match
  // (its peer died) never counts.
  bool remade_in_vain(double now_s, double grace_s) const {
    return !ever_matched_ && unmatched_ && (remakes_ >= 2 || (remakes_ == 1 && now_s - since_ >= grace_s));
  }

 private:
  double first_s_, max_s_, wait_s_;
  bool unmatched_ = false;
  double since_ = 0;  // unmatched since, when unmatched_ (since the last remake, after one)
  unsigned remakes_ = 0;  // due() said so (counts for remade_in_vain only while never matched)
  bool ever_matched_ = false;
};

}  // namespace firl::dds
