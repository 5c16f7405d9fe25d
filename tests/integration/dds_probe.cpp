// Test tool: one side of a two-process DDS exchange.
//   dds_probe send PROFILE N      publishes N status messages, one 81k-float weights message and
//                                 a burst of 30 perceptions (within the writer's data-sharing pool
//                                 of 32, idl/profiles); stays until the receiver has gone
//   dds_probe receive PROFILE N   prints what arrives; exits 0 once N statuses, the weights and 30
//                                 perceptions came, and says how many data-sharing segments of
//                                 other processes it maps (the perceptions' pool: a bounded type)
// The domain comes from FIRL_DOMAIN, so every test stays on its own.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "dds/endpoint.hpp"

using namespace firl;

constexpr int kPerceptions = 30;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: dds_probe send|receive local|local-udp|local-shm N\n");
    return 2;
  }
  const std::string mode = argv[1];
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;
  const std::string profile = argv[2];
  const int n = std::atoi(argv[3]);
  try {
    // local-udp and local-shm are selected through a profile override: same file, other
    // participant profile.
    if (profile != "local") setenv("FIRL_PARTICIPANT_PROFILE", profile.c_str(), 1);
    firl::dds::Participant p(cfg, "dds_probe_" + mode);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    if (mode == "send") {
      firl::dds::Writer<Status> status(p);
      firl::dds::Writer<WeightsMsg> weights(p);
      firl::dds::Writer<Perception> perception(p);
      while ((status.matched() == 0 || weights.matched() == 0 || perception.matched() == 0) &&
             std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (status.matched() == 0) {
        std::fprintf(stderr, "no reader matched\n");
        return 1;
      }
      WeightsMsg w;
      w.version = 7;
      w.arch = "gnn";
      Tensor t;
      t.name = "big";
      t.shape = {81000};
      t.data.resize(81000);
      for (size_t i = 0; i < t.data.size(); ++i) t.data[i] = static_cast<float>(i) * 0.5f;
      w.tensors.push_back(t);
      weights.write(w);
      for (int i = 0; i < n; ++i) {
        Status s;
        s.role = Role::kTool;
        s.id = static_cast<uint32_t>(i);  // one instance per message: keep-last 1 keeps them all
        s.round = static_cast<uint32_t>(i);
        s.text = "hello " + std::to_string(i);
        status.write(s);
      }
      // A data-sharing reader that has not matched the writer yet starts after what was written
      // before (volatile): wait for the receiver to say its perception reader is matched.
      firl::dds::Signal ready_signal;
      firl::dds::Reader<Control> ready(p, &ready_signal);
      std::vector<Control> said;
      while (said.empty() && std::chrono::steady_clock::now() < deadline) {
        ready_signal.wait_for(std::chrono::milliseconds(50));
        ready.take(said);
      }
      if (said.empty()) {
        std::fprintf(stderr, "the receiver never said its perception reader is matched\n");
        return 1;
      }
      // Bursts of 30 until the receiver says it has them all (it keeps each round once): like the
      // coordinator's and agents' re-sends, this repairs what a reader that matched a moment late
      // missed (seen with local-shm in 1 of 8 runs of a single burst: the reader heard none of it).
      int refused = 0, bursts = 0;
      while (said.size() < 2 && std::chrono::steady_clock::now() < deadline) {  // "matched", then "all heard"
        ++bursts;
        for (int i = 0; i < kPerceptions; ++i) {
          Perception q;
          q.agent_id = static_cast<uint32_t>(i);
          q.round = static_cast<uint32_t>(i);
          q.neighbours = {NeighbourSense{1, {1.0, 2.0}}, NeighbourSense{2, {static_cast<double>(i), 0.0}}};
          if (!perception.write(q)) ++refused;
        }
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
        while (said.size() < 2 && ready_signal.wait_until(until)) ready.take(said);
      }
      status.wait_acked(10.0);
      weights.wait_acked(10.0);
      perception.wait_acked(10.0);
      std::printf("sent %d, perceptions refused %d, perception bursts %d\n", n, refused, bursts);
      std::fflush(stdout);
      // The receiver looks at what it maps of ours before it leaves.
      while (perception.matched() > 0 && std::chrono::steady_clock::now() < deadline + std::chrono::seconds(10))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      return 0;
    }
    firl::dds::Signal signal;
    firl::dds::Reader<Status> status(p, &signal);
    firl::dds::Reader<WeightsMsg> weights(p, &signal);
    firl::dds::Reader<Perception> perception(p, &signal);
    firl::dds::Writer<Control> ready(p);  // transient-local: the sender hears it whenever it matches
    bool said_ready = false, said_all = false;
    std::set<uint32_t> rounds_heard;
    int got = 0, got_perceptions = 0;
    bool got_weights = false;
    double offset_sum = 0;
    std::vector<Status> ss;
    std::vector<WeightsMsg> ws;
    std::vector<Perception> ps;
    while (std::chrono::steady_clock::now() < deadline && (got < n || !got_weights || got_perceptions < kPerceptions)) {
      signal.wait_for(std::chrono::milliseconds(100));
      if (!said_ready && perception.matched() > 0) {
        Control c;
        c.text = "perceptions matched";
        said_ready = ready.write(c);
      }
      ss.clear();
      ws.clear();
      status.take(ss);
      weights.take(ws);
      ps.clear();
      perception.take(ps);
      for (const auto& q : ps) {
        if (!rounds_heard.insert(q.round).second) continue;
        ++got_perceptions;
        for (const auto& s : q.neighbours) offset_sum += s.rel.x + s.rel.y;
      }
      if (!said_all && got_perceptions >= kPerceptions) {
        Control c;
        c.text = "perceptions all heard";
        said_all = ready.write(c);
      }
      for (const auto& s : ss) {
        std::printf("status round=%u text=%s\n", s.round, s.text.c_str());
        ++got;
      }
      for (const auto& w : ws) {
        double sum = 0;
        for (float f : w.tensors.at(0).data) sum += f;
        std::printf("weights version=%u floats=%zu sum=%.1f\n", w.version, w.tensors.at(0).data.size(), sum);
        got_weights = true;
      }
      std::fflush(stdout);
    }
    ready.wait_acked(5.0);  // the sender stops its bursts on "all heard"
    std::printf("perceptions %d offset_sum=%.1f\n", got_perceptions, offset_sum);
    // Data-sharing delivery: this reader maps the writer's pool, a segment of another participant.
    std::set<std::string> others;
    std::ifstream maps("/proc/self/maps");
    for (std::string line; std::getline(maps, line);) {
      const size_t at = line.find("/fast_datasharing_");
      if (at != std::string::npos && line.find(p.data_sharing_prefix()) == std::string::npos)
        others.insert(line.substr(at));
    }
    std::printf("data-sharing segments of others mapped: %zu\n", others.size());
    return (got >= n && got_weights && got_perceptions >= kPerceptions) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_probe: %s\n", e.what());
    return 1;
  }
}
