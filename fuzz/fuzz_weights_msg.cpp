// Fuzzes the weights-message check (policy/policy_weights.cpp, from_message), the gate every
// WeightsMsg from the weights topic goes through before an agent runs it: any message is either
// valid weights or a PolicyError; accepted weights run in the Eigen Q-network, and converting them
// back gives the same message.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.hpp"
#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"

namespace fp = firl::policy;
using firl::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  bool fix_checksum = false;
  firl::WeightsMsg msg = firl::fuzz::decode_weights_msg(data, size, fix_checksum);
  if (fix_checksum) msg.checksum = fp::checksum(msg);
  fp::Weights w;
  try {
    w = fp::from_message(msg);
  } catch (const fp::PolicyError&) {
    return 0;
  }
  // Accepted: valid, usable by the agents, and the very message it came from.
  fp::validate(w);
  const fp::EigenQNet net(w);
  const std::vector<float> self(w.spec.in, 0.5f);
  const std::vector<float> other(w.spec.in, -0.25f);
  require(net.q_values(self, {&other}).size() == w.spec.actions, "one Q-value per action");
  const firl::WeightsMsg back = fp::to_message(w);
  require(back.checksum == msg.checksum && back.version == msg.version && back.arch == msg.arch &&
              back.feature_set == msg.feature_set && back.tensors.size() == msg.tensors.size(),
          "to_message(from_message(m)) == m");
  for (size_t i = 0; i < msg.tensors.size(); ++i)
    require(back.tensors[i].name == msg.tensors[i].name && back.tensors[i].shape == msg.tensors[i].shape &&
                back.tensors[i].data == msg.tensors[i].data,
            "to_message(from_message(m)) keeps every tensor");
  return 0;
}
