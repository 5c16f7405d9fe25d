// Spec, expected tensor layout, validation, checksum and message conversion of policy weights.
#include "policy/policy_weights.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

#include "protocol/crc32.hpp"

namespace firl::policy {

namespace {

// CRC-32 over the message fields, in a fixed byte order.
class Crc32 {
 public:
  void bytes(const void* data, size_t n) { crc_ = crc32(data, n, crc_); }
  // Little-endian u32, whatever the host order.
  void u32(uint32_t v) {
    const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                                static_cast<unsigned char>(v >> 16),
                                static_cast<unsigned char>(v >> 24)};
    bytes(b, 4);
  }
  // Length-prefixed, so that ("ab","c") and ("a","bc") differ.
  void str(const std::string& s) {
    u32(static_cast<uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  uint32_t value() const { return crc_; }

 private:
  uint32_t crc_ = 0;
};

std::string shape_string(const std::vector<uint32_t>& shape) {
  std::ostringstream os;
  os << '[';
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << ']';
  return os.str();
}

size_t element_count(const std::vector<uint32_t>& shape) {
  size_t n = 1;
  for (uint32_t d : shape) n *= d;
  return n;
}

const Tensor* find_tensor(const std::vector<Tensor>& tensors, const std::string& name) {
  for (const auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

// Reads one dimension of a named 2-D tensor for spec inference; throws naming what is missing.
uint32_t dim_of(const std::vector<Tensor>& tensors, const std::string& name, size_t axis) {
  const Tensor* t = find_tensor(tensors, name);
  if (t == nullptr) throw PolicyError("weights: missing tensor '" + name + "'");
  if (t->shape.size() != 2)
    throw PolicyError("weights: tensor '" + name + "' has shape " + shape_string(t->shape) +
                      ", expected 2 dimensions");
  return t->shape[axis];
}

}  // namespace

std::string Spec::describe() const {
  std::ostringstream os;
  os << arch << '/' << feature_set << " in=" << in << " hidden=" << hidden << ',' << hidden2
     << " actions=" << actions;
  return os.str();
}

std::vector<std::pair<std::string, std::vector<uint32_t>>> expected_tensors(const Spec& s) {
  if (s.arch == "gnn") {
    return {{"conv.lin.weight", {s.hidden, s.in}}, {"conv.att_l", {s.hidden}},
            {"conv.att_r", {s.hidden}},            {"conv.bias", {s.hidden}},
            {"l1.weight", {s.hidden2, s.hidden}},  {"l1.bias", {s.hidden2}},
            {"l2.weight", {s.actions, s.hidden2}}, {"l2.bias", {s.actions}}};
  }
  if (s.arch == "mlp") {
    return {{"l0.weight", {s.hidden, s.in}},       {"l0.bias", {s.hidden}},
            {"l1.weight", {s.hidden2, s.hidden}},  {"l1.bias", {s.hidden2}},
            {"l2.weight", {s.actions, s.hidden2}}, {"l2.bias", {s.actions}}};
  }
  throw PolicyError("unknown architecture '" + s.arch + "' (allowed: gnn, mlp)");
}

const Tensor& Weights::at(const std::string& name) const {
  const Tensor* t = find_tensor(tensors, name);
  if (t == nullptr)
    throw PolicyError("weights " + spec.describe() + ": no tensor '" + name + "'");
  return *t;
}

void validate(const Weights& w) {
  if (w.spec.feature_set != "firl" && w.spec.feature_set != "nofield")
    throw PolicyError("weights: unknown feature set '" + w.spec.feature_set +
                      "' (allowed: firl, nofield)");
  if (w.spec.in == 0 || w.spec.hidden == 0 || w.spec.hidden2 == 0 || w.spec.actions == 0)
    throw PolicyError("weights: spec " + w.spec.describe() + " has a zero size");
  const auto expected = expected_tensors(w.spec);
  if (w.tensors.size() != expected.size())
    throw PolicyError("weights " + w.spec.describe() + ": " + std::to_string(w.tensors.size()) +
                      " tensors, expected " + std::to_string(expected.size()));
  for (size_t i = 0; i < expected.size(); ++i) {
    const Tensor& t = w.tensors[i];
    const auto& [name, shape] = expected[i];
    if (t.name != name)
      throw PolicyError("weights: tensor " + std::to_string(i) + " is '" + t.name +
                        "', expected '" + name + "'");
    if (t.shape != shape)
      throw PolicyError("weights: tensor '" + name + "' has shape " + shape_string(t.shape) +
                        ", expected " + shape_string(shape));
    if (t.data.size() != element_count(shape))
      throw PolicyError("weights: tensor '" + name + "' has " + std::to_string(t.data.size()) +
                        " values, shape " + shape_string(shape) + " needs " +
                        std::to_string(element_count(shape)));
    for (size_t k = 0; k < t.data.size(); ++k)
      if (!std::isfinite(t.data[k]))
        throw PolicyError("weights: tensor '" + name + "' has a non-finite value at index " +
                          std::to_string(k));
  }
}

uint32_t checksum(const WeightsMsg& msg) {
  Crc32 crc;
  crc.u32(msg.version);
  crc.str(msg.arch);
  crc.str(msg.feature_set);
  crc.u32(static_cast<uint32_t>(msg.tensors.size()));
  for (const auto& t : msg.tensors) {
    crc.str(t.name);
    crc.u32(static_cast<uint32_t>(t.shape.size()));
    for (uint32_t d : t.shape) crc.u32(d);
    crc.u32(static_cast<uint32_t>(t.data.size()));
    // float32 bytes in little-endian order (the host order on every supported platform)
    static_assert(sizeof(float) == 4, "float32 expected");
    crc.bytes(t.data.data(), t.data.size() * sizeof(float));
  }
  return crc.value();
}

WeightsMsg to_message(const Weights& w) {
  WeightsMsg msg;
  msg.version = w.version;
  msg.arch = w.spec.arch;
  msg.feature_set = w.spec.feature_set;
  msg.tensors = w.tensors;
  msg.checksum = checksum(msg);
  return msg;
}

Weights from_message(const WeightsMsg& msg) {
  const uint32_t crc = checksum(msg);
  if (crc != msg.checksum) {
    std::ostringstream os;
    os << "weights message version " << msg.version << ": checksum mismatch (message 0x"
       << std::hex << msg.checksum << ", computed 0x" << crc << ")";
    throw PolicyError(os.str());
  }
  if (msg.arch != "gnn" && msg.arch != "mlp")
    throw PolicyError("weights message version " + std::to_string(msg.version) +
                      ": unknown architecture '" + msg.arch + "' (allowed: gnn, mlp)");
  // The sizes follow from the first, middle and last layer shapes.
  Weights w;
  w.version = msg.version;
  w.spec.arch = msg.arch;
  w.spec.feature_set = msg.feature_set;
  const std::string first = msg.arch == "gnn" ? "conv.lin.weight" : "l0.weight";
  w.spec.hidden = dim_of(msg.tensors, first, 0);
  w.spec.in = dim_of(msg.tensors, first, 1);
  w.spec.hidden2 = dim_of(msg.tensors, "l1.weight", 0);
  w.spec.actions = dim_of(msg.tensors, "l2.weight", 0);
  w.tensors = msg.tensors;
  try {
    validate(w);
  } catch (const PolicyError& e) {
    throw PolicyError("weights message version " + std::to_string(msg.version) + ": " + e.what());
  }
  return w;
}

}  // namespace firl::policy
