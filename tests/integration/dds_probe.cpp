// Test tool: one side of a two-process DDS exchange.
//   dds_probe send PROFILE N      publishes N status messages, one 81k-float weights message and
//                                 a burst of 30 decisions (within the writer's data-sharing pool
//                                 of 32, idl/profiles); stays until the receiver has gone
//   dds_probe receive PROFILE N   prints what arrives; exits 0 once N statuses, the weights and 30
//                                 decisions came, and says how many data-sharing segments of
//                                 other processes it maps (the decisions' pool: a bounded type)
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

constexpr int kDecisions = 30;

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
      firl::dds::Writer<Decision> decision(p);
      while ((status.matched() == 0 || weights.matched() == 0 || decision.matched() == 0) &&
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
      int refused = 0;
      // A data-sharing reader that has not matched the writer yet starts after what was written
      // before (volatile): wait for the receiver to say its decision reader is matched.
      firl::dds::Signal ready_signal;
      firl::dds::Reader<Control> ready(p, &ready_signal);
      std::vector<Control> said;
      while (said.empty() && std::chrono::steady_clock::now() < deadline) {
        ready_signal.wait_for(std::chrono::milliseconds(50));
        ready.take(said);
      }
      if (said.empty()) {
        std::fprintf(stderr, "the receiver never said its decision reader is matched\n");
        return 1;
      }
      for (int i = 0; i < kDecisions; ++i) {
        Decision d;
        d.agent_id = static_cast<uint32_t>(i);
        d.round = static_cast<uint32_t>(i);
        d.action = static_cast<uint16_t>(i % 9);
        d.features = {1.0f, 2.0f, static_cast<float>(i)};
        if (!decision.write(d)) ++refused;
      }
      status.wait_acked(10.0);
      weights.wait_acked(10.0);
      decision.wait_acked(10.0);
      std::printf("sent %d, decisions refused %d\n", n, refused);
      std::fflush(stdout);
      // The receiver looks at what it maps of ours before it leaves.
      while (decision.matched() > 0 && std::chrono::steady_clock::now() < deadline + std::chrono::seconds(10))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      return 0;
    }
    firl::dds::Signal signal;
    firl::dds::Reader<Status> status(p, &signal);
    firl::dds::Reader<WeightsMsg> weights(p, &signal);
    firl::dds::Reader<Decision> decision(p, &signal);
    firl::dds::Writer<Control> ready(p);  // transient-local: the sender hears it whenever it matches
    bool said_ready = false;
    int got = 0, got_decisions = 0;
    bool got_weights = false;
    float feature_sum = 0;
    std::vector<Status> ss;
    std::vector<WeightsMsg> ws;
    std::vector<Decision> ds;
    while (std::chrono::steady_clock::now() < deadline && (got < n || !got_weights || got_decisions < kDecisions)) {
      signal.wait_for(std::chrono::milliseconds(100));
      if (!said_ready && decision.matched() > 0) {
        Control c;
        c.text = "decisions matched";
        said_ready = ready.write(c);
      }
      ss.clear();
      ws.clear();
      status.take(ss);
      weights.take(ws);
      ds.clear();
      decision.take(ds);
      for (const auto& d : ds) {
        ++got_decisions;
        for (float f : d.features) feature_sum += f;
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
    std::printf("decisions %d feature_sum=%.1f\n", got_decisions, feature_sum);
    // Data-sharing delivery: this reader maps the writer's pool, a segment of another participant.
    std::set<std::string> others;
    std::ifstream maps("/proc/self/maps");
    for (std::string line; std::getline(maps, line);) {
      const size_t at = line.find("/fast_datasharing_");
      if (at != std::string::npos && line.find(p.data_sharing_prefix()) == std::string::npos)
        others.insert(line.substr(at));
    }
    std::printf("data-sharing segments of others mapped: %zu\n", others.size());
    return (got >= n && got_weights && got_decisions >= kDecisions) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_probe: %s\n", e.what());
    return 1;
  }
}
