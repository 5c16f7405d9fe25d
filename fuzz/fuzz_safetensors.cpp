// Fuzzes the safetensors policy reader (policy/safetensors.cpp, parse_safetensors): any bytes are
// either valid weights or a PolicyError naming the file; accepted weights run in the Eigen
// Q-network and survive a write/read round trip and a message round trip unchanged.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.hpp"
#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"

namespace fp = firl::policy;
using firl::fuzz::require;

namespace {

bool same(const fp::Weights& a, const fp::Weights& b) {
  if (a.version != b.version || a.spec != b.spec || a.tensors.size() != b.tensors.size()) return false;
  for (size_t i = 0; i < a.tensors.size(); ++i) {
    const firl::Tensor& x = a.tensors[i];
    const firl::Tensor& y = b.tensors[i];
    if (x.name != y.name || x.shape != y.shape || x.data != y.data) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  fp::Weights w;
  try {
    w = fp::parse_safetensors(bytes, "fuzz.safetensors");
  } catch (const fp::PolicyError& e) {
    const std::string what = e.what();
    require(what.rfind("fuzz.safetensors:", 0) == 0, "a policy file error names the file:", what);
    return 0;
  }
  // Accepted: valid, usable by the agents, and the same after writing and reading it again.
  fp::validate(w);
  const fp::EigenQNet net(w);
  const std::vector<float> self(w.spec.in, 0.5f);
  const std::vector<float> other(w.spec.in, -0.25f);
  require(net.q_values(self, {&other, &self}).size() == w.spec.actions, "one Q-value per action");
  require(same(fp::parse_safetensors(fp::serialize_safetensors(w), "again"), w),
          "serialize/parse round trip keeps the weights");
  require(same(fp::from_message(fp::to_message(w)), w), "message round trip keeps the weights");
  return 0;
}
