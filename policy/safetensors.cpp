// safetensors policy files: writing (atomic), reading and strict validation of every field.
// Format (https://github.com/huggingface/safetensors): u64 little-endian header length N, N bytes
// of JSON {"__metadata__": {str: str}, name: {"dtype", "shape", "data_offsets": [begin, end]}},
// then the data buffer; offsets are relative to the buffer start, tensors contiguous, no holes.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "policy/policy_weights.hpp"

namespace firl::policy {

namespace {

constexpr uint64_t kMaxHeader = 100u * 1024u * 1024u;  // the Python library's own limit

std::string shape_string(const std::vector<uint32_t>& shape) {
  std::ostringstream os;
  os << '[';
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << ']';
  return os.str();
}

bool host_is_little_endian() {
  const uint32_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Parses a metadata value (a JSON string) holding an unsigned 32-bit decimal number.
uint32_t metadata_u32(const nlohmann::json& meta, const std::string& key, const std::string& file,
                      uint64_t header_offset) {
  auto it = meta.find(key);
  if (it == meta.end())
    throw PolicyError(file + ": header at offset " + std::to_string(header_offset) +
                      ": __metadata__ has no key '" + key + "'");
  if (!it->is_string())
    throw PolicyError(file + ": __metadata__ key '" + key + "' is not a string");
  const std::string s = it->get<std::string>();
  if (s.empty() || s.size() > 10 || !std::all_of(s.begin(), s.end(), [](char c) {
        return c >= '0' && c <= '9';
      }))
    throw PolicyError(file + ": __metadata__ key '" + key + "' = '" + s +
                      "' is not an unsigned integer");
  const uint64_t v = std::stoull(s);
  if (v > std::numeric_limits<uint32_t>::max())
    throw PolicyError(file + ": __metadata__ key '" + key + "' = '" + s + "' is out of range");
  return static_cast<uint32_t>(v);
}

std::string metadata_str(const nlohmann::json& meta, const std::string& key,
                         const std::string& file) {
  auto it = meta.find(key);
  if (it == meta.end()) throw PolicyError(file + ": __metadata__ has no key '" + key + "'");
  if (!it->is_string())
    throw PolicyError(file + ": __metadata__ key '" + key + "' is not a string");
  return it->get<std::string>();
}

uint64_t json_u64(const nlohmann::json& v, const std::string& what, const std::string& file) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    throw PolicyError(file + ": " + what + " is not a non-negative integer");
  return v.get<uint64_t>();
}

struct Entry {
  std::string name;
  std::vector<uint32_t> shape;
  uint64_t begin = 0;
  uint64_t end = 0;
};

}  // namespace

std::string serialize_safetensors(const Weights& w) {
  validate(w);
  if (!host_is_little_endian()) throw PolicyError("safetensors: big-endian hosts not supported");
  // Header: metadata, then tensors in order with contiguous offsets.
  nlohmann::ordered_json header;
  header["__metadata__"] = {{"arch", w.spec.arch},
                            {"feature_set", w.spec.feature_set},
                            {"in", std::to_string(w.spec.in)},
                            {"hidden", std::to_string(w.spec.hidden)},
                            {"hidden2", std::to_string(w.spec.hidden2)},
                            {"actions", std::to_string(w.spec.actions)},
                            {"version", std::to_string(w.version)}};
  uint64_t offset = 0;
  for (const auto& t : w.tensors) {
    const uint64_t bytes = t.data.size() * sizeof(float);
    header[t.name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string json = header.dump();
  // Pad with spaces so that the data buffer starts 8-byte aligned, as the Python writer does.
  json.append((8 - json.size() % 8) % 8, ' ');
  std::string out;
  out.reserve(8 + json.size() + offset);
  const uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((n >> (8 * i)) & 0xFFu));
  out += json;
  for (const auto& t : w.tensors)
    out.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * sizeof(float));
  return out;
}

void save_safetensors(const std::string& path, const Weights& w) {
  const std::string bytes = serialize_safetensors(w);
  // Write a temporary file beside the target, flush it to disk, then rename over the target.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr)
    throw PolicyError(path + ": cannot create '" + tmp + "': " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw PolicyError(path + ": cannot write '" + tmp + "': " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw PolicyError(path + ": cannot rename '" + tmp + "': " + std::strerror(e));
  }
}

Weights load_safetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PolicyError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw PolicyError(path + ": read error");
  return parse_safetensors(buf.str(), path);
}

Weights parse_safetensors(const std::string& bytes, const std::string& file) {
  if (!host_is_little_endian()) throw PolicyError("safetensors: big-endian hosts not supported");
  // Header length.
  if (bytes.size() < 8)
    throw PolicyError(file + ": truncated at offset " + std::to_string(bytes.size()) +
                      ": needs an 8-byte header length");
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  if (n < 2 || n > kMaxHeader)
    throw PolicyError(file + ": offset 0: header length " + std::to_string(n) + " is not in [2, " +
                      std::to_string(kMaxHeader) + "]");
  if (n > bytes.size() - 8)
    throw PolicyError(file + ": offset 0: header length " + std::to_string(n) +
                      " exceeds the file (" + std::to_string(bytes.size()) +
                      " bytes): truncated at offset " + std::to_string(bytes.size()));
  const uint64_t data_start = 8 + n;
  const uint64_t data_size = bytes.size() - data_start;

  // JSON header.
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + static_cast<long>(data_start));
  } catch (const nlohmann::json::parse_error& e) {
    throw PolicyError(file + ": bad JSON header at offset " + std::to_string(8 + e.byte) + ": " +
                      e.what());
  } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
    throw PolicyError(file + ": bad JSON header at offset 8: " + e.what());
  }
  if (!header.is_object())
    throw PolicyError(file + ": offset 8: header is not a JSON object");

  // Metadata: the spec and version.
  auto meta_it = header.find("__metadata__");
  if (meta_it == header.end() || !meta_it->is_object())
    throw PolicyError(file + ": header at offset 8 has no '__metadata__' object (not a firl policy)");
  const nlohmann::json& meta = *meta_it;
  Weights w;
  w.spec.arch = metadata_str(meta, "arch", file);
  w.spec.feature_set = metadata_str(meta, "feature_set", file);
  w.spec.in = metadata_u32(meta, "in", file, 8);
  w.spec.hidden = metadata_u32(meta, "hidden", file, 8);
  w.spec.hidden2 = metadata_u32(meta, "hidden2", file, 8);
  w.spec.actions = metadata_u32(meta, "actions", file, 8);
  w.version = metadata_u32(meta, "version", file, 8);

  // Tensor entries: dtype, shape, offsets within the data buffer.
  std::vector<Entry> entries;
  for (auto it = header.begin(); it != header.end(); ++it) {
    if (it.key() == "__metadata__") continue;
    const std::string key = "tensor '" + it.key() + "'";
    const nlohmann::json& v = it.value();
    if (!v.is_object()) throw PolicyError(file + ": " + key + " is not an object");
    auto dt = v.find("dtype");
    if (dt == v.end() || !dt->is_string())
      throw PolicyError(file + ": " + key + " has no dtype");
    if (dt->get<std::string>() != "F32")
      throw PolicyError(file + ": " + key + " has dtype '" + dt->get<std::string>() +
                        "', expected 'F32'");
    auto sh = v.find("shape");
    if (sh == v.end() || !sh->is_array()) throw PolicyError(file + ": " + key + " has no shape");
    Entry e;
    e.name = it.key();
    uint64_t count = 1;
    for (const auto& d : *sh) {
      const uint64_t dim = json_u64(d, key + " shape entry", file);
      if (dim > std::numeric_limits<uint32_t>::max())
        throw PolicyError(file + ": " + key + " shape entry " + std::to_string(dim) + " too large");
      e.shape.push_back(static_cast<uint32_t>(dim));
      count *= dim;
      if (count > data_size) break;  // guarded below by the byte count check
    }
    auto off = v.find("data_offsets");
    if (off == v.end() || !off->is_array() || off->size() != 2)
      throw PolicyError(file + ": " + key + " has no data_offsets [begin, end]");
    e.begin = json_u64((*off)[0], key + " data_offsets[0]", file);
    e.end = json_u64((*off)[1], key + " data_offsets[1]", file);
    if (e.begin > e.end || e.end > data_size)
      throw PolicyError(file + ": " + key + " data_offsets [" + std::to_string(e.begin) + ", " +
                        std::to_string(e.end) + "] out of range: data buffer at offset " +
                        std::to_string(data_start) + " has " + std::to_string(data_size) +
                        " bytes");
    if (count > data_size || e.end - e.begin != count * sizeof(float))
      throw PolicyError(file + ": " + key + " shape " + shape_string(e.shape) + " needs " +
                        std::to_string(count * sizeof(float)) + " bytes, data_offsets give " +
                        std::to_string(e.end - e.begin));
    entries.push_back(std::move(e));
  }

  // Offsets must tile the data buffer: no overlap, no hole, nothing after the last tensor.
  std::vector<const Entry*> sorted;
  for (const auto& e : entries) sorted.push_back(&e);
  std::sort(sorted.begin(), sorted.end(), [](const Entry* a, const Entry* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  uint64_t cursor = 0;
  for (const Entry* e : sorted) {
    if (e->begin < cursor)
      throw PolicyError(file + ": tensor '" + e->name + "' data_offsets begin " +
                        std::to_string(e->begin) + " overlaps the previous tensor (ends at " +
                        std::to_string(cursor) + ")");
    if (e->begin > cursor)
      throw PolicyError(file + ": tensor '" + e->name + "' data_offsets begin " +
                        std::to_string(e->begin) + " leaves a hole after offset " +
                        std::to_string(cursor));
    cursor = e->end;
  }
  if (cursor != data_size)
    throw PolicyError(file + ": data buffer at offset " + std::to_string(data_start) + " has " +
                      std::to_string(data_size) + " bytes, tensors cover " +
                      std::to_string(cursor));

  // Tensors in the order the spec requires, with the shapes it requires.
  std::vector<std::pair<std::string, std::vector<uint32_t>>> expected;
  try {
    expected = expected_tensors(w.spec);
  } catch (const PolicyError& e) {
    throw PolicyError(file + ": __metadata__ key 'arch': " + e.what());
  }
  if (entries.size() != expected.size())
    throw PolicyError(file + ": " + std::to_string(entries.size()) + " tensors, spec " +
                      w.spec.describe() + " needs " + std::to_string(expected.size()));
  for (const auto& [name, shape] : expected) {
    const std::string& wanted = name;  // C++17 lambdas cannot capture a structured binding
    auto it = std::find_if(entries.begin(), entries.end(),
                           [&](const Entry& e) { return e.name == wanted; });
    if (it == entries.end())
      throw PolicyError(file + ": missing tensor '" + name + "' for spec " + w.spec.describe());
    if (it->shape != shape)
      throw PolicyError(file + ": tensor '" + name + "' has shape " + shape_string(it->shape) +
                        ", spec " + w.spec.describe() + " needs " + shape_string(shape));
    Tensor t;
    t.name = name;
    t.shape = shape;
    t.data.resize((it->end - it->begin) / sizeof(float));
    std::memcpy(t.data.data(), bytes.data() + data_start + it->begin, it->end - it->begin);
    w.tensors.push_back(std::move(t));
  }
  try {
    validate(w);
  } catch (const PolicyError& e) {
    throw PolicyError(file + ": " + e.what());
  }
  return w;
}

}  // namespace firl::policy
