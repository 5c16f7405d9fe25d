// Test tool: one side of a two-process DDS exchange.
//   dds_probe send PROFILE N      publishes N status messages and one 81k-float weights message
//   dds_probe receive PROFILE N   prints what arrives; exits 0 once N statuses and the weights came
// The domain comes from FIRL_DOMAIN, so every test stays on its own.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "dds/endpoint.hpp"

using namespace firl;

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
      while ((status.matched() == 0 || weights.matched() == 0) && std::chrono::steady_clock::now() < deadline)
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
      status.wait_acked(10.0);
      weights.wait_acked(10.0);
      std::printf("sent %d\n", n);
      return 0;
    }
    firl::dds::Signal signal;
    firl::dds::Reader<Status> status(p, &signal);
    firl::dds::Reader<WeightsMsg> weights(p, &signal);
    int got = 0;
    bool got_weights = false;
    std::vector<Status> ss;
    std::vector<WeightsMsg> ws;
    while (std::chrono::steady_clock::now() < deadline && (got < n || !got_weights)) {
      signal.wait_for(std::chrono::milliseconds(100));
      ss.clear();
      ws.clear();
      status.take(ss);
      weights.take(ws);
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
    return (got >= n && got_weights) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_probe: %s\n", e.what());
    return 1;
  }
}
