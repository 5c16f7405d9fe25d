// A policy's weights as plain named float32 tensors, with the architecture they belong to:
// what the learner produces, what travels in a `weights` message, what a safetensors policy file
// holds, and what the agents' Eigen Q-network is built from. No libtorch here.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "protocol/messages.hpp"

namespace firl::policy {

// Architecture of a Q-network. `arch` is "gnn" (SuperGAT-MX -> ReLU -> Linear -> ReLU -> Linear)
// or "mlp" (Linear -> ReLU -> Linear -> ReLU -> Linear); `feature_set` is "firl" or "nofield".
struct Spec {
  std::string arch = "gnn";
  std::string feature_set = "firl";
  uint32_t in = 3;         // node feature size
  uint32_t hidden = 256;   // gnn: SuperGAT width; mlp: first layer width
  uint32_t hidden2 = 256;  // second layer width
  uint32_t actions = 54;

  bool operator==(const Spec& o) const {
    return arch == o.arch && feature_set == o.feature_set && in == o.in && hidden == o.hidden &&
           hidden2 == o.hidden2 && actions == o.actions;
  }
  bool operator!=(const Spec& o) const { return !(*this == o); }
  std::string describe() const;  // e.g. "gnn/firl in=3 hidden=256,256 actions=54"
};

// Tensor names and shapes, in order, that a Spec requires.
//   gnn: conv.lin.weight [hidden, in], conv.att_l [hidden], conv.att_r [hidden], conv.bias [hidden],
//        l1.weight [hidden2, hidden], l1.bias [hidden2], l2.weight [actions, hidden2], l2.bias [actions]
//   mlp: l0.weight [hidden, in], l0.bias [hidden], l1.weight [hidden2, hidden], l1.bias [hidden2],
//        l2.weight [actions, hidden2], l2.bias [actions]
// Linear weights are [out, in], row-major, as in PyTorch.
std::vector<std::pair<std::string, std::vector<uint32_t>>> expected_tensors(const Spec& spec);

struct Weights {
  uint32_t version = 0;
  Spec spec;
  std::vector<Tensor> tensors;  // in the order of expected_tensors(spec)

  const Tensor& at(const std::string& name) const;  // throws PolicyError if absent
};

class PolicyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws PolicyError naming the first tensor whose name or shape does not fit `spec`, or any
// non-finite value.
void validate(const Weights& w);

// CRC-32 (IEEE) over version, arch, feature set, and each tensor's name, shape and data bytes.
uint32_t checksum(const WeightsMsg& msg);
WeightsMsg to_message(const Weights& w);  // fills the checksum
// Checks checksum, architecture string and shapes; throws PolicyError saying what is wrong.
Weights from_message(const WeightsMsg& msg);

// safetensors file (8-byte little-endian header length, JSON header with dtype "F32", shape and
// data_offsets per tensor, raw little-endian data). The spec and version go in "__metadata__"
// (keys arch, feature_set, in, hidden, hidden2, actions, version). Writes atomically (temp + rename).
void save_safetensors(const std::string& path, const Weights& w);
// Throws PolicyError naming the file and the offset or key that is wrong, for truncated,
// corrupted or foreign files.
Weights load_safetensors(const std::string& path);
Weights parse_safetensors(const std::string& bytes, const std::string& name);
// The bytes save_safetensors writes (header padded with spaces to a multiple of 8, tensors in
// the order of expected_tensors, contiguous). Throws PolicyError if validate(w) fails.
std::string serialize_safetensors(const Weights& w);

}  // namespace firl::policy
