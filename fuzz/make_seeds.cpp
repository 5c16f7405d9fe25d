// Writes the fuzzers' seed corpora with firl's own writers (no binary file is kept in the
// repository):  firl_fuzz_seeds OUT_DIR [CONFIG.yaml ...]
//   OUT_DIR/config/       the given YAML files, and the default config as to_yaml writes it
//   OUT_DIR/safetensors/  small valid policies (gnn/firl, mlp/nofield) from serialize_safetensors
//   OUT_DIR/weights_msg/  the same weights as messages (fuzz_support.hpp byte form)
//   OUT_DIR/mcap/         small recordings from McapWriter, one per compression
//   OUT_DIR/export/       exports serialized as their DDS writer does (fastddsgen's serializer)
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include "config/config.hpp"
#include "dds/topics.hpp"
#include "fuzz/fuzz_support.hpp"
#include "policy/policy_weights.hpp"
#include "recorder/mcap_writer.hpp"

namespace fs = std::filesystem;
namespace fp = firl::policy;
namespace fr = firl::recorder;

namespace {

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Valid weights of a small network (a few hundred values: mutations stay meaningful).
fp::Weights small_weights(const std::string& arch, const std::string& feature_set, uint32_t seed) {
  fp::Weights w;
  w.version = seed;
  w.spec.arch = arch;
  w.spec.feature_set = feature_set;
  w.spec.in = feature_set == "firl" ? 3 : 2;
  w.spec.hidden = 4;
  w.spec.hidden2 = 3;
  w.spec.actions = 6;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  for (const auto& [name, shape] : fp::expected_tensors(w.spec)) {
    firl::Tensor t;
    t.name = name;
    t.shape = shape;
    size_t n = 1;
    for (uint32_t d : shape) n *= d;
    for (size_t i = 0; i < n; ++i) t.data.push_back(u(rng));
    w.tensors.push_back(std::move(t));
  }
  return w;
}

// A recording like the recorder's: schemas, channels with metadata, messages over several small
// chunks (each with its message indexes), metadata and the full summary.
void write_mcap(const fs::path& path, fr::Compression compression) {
  fr::McapWriterOptions o;
  o.compression = compression;
  o.chunk_bytes = 200;
  fr::McapWriter w(path.string(), o);
  const uint16_t s1 = w.add_schema("firl::msg::Status", "omgidl", "module firl { struct Status { long id; }; };");
  const uint16_t s2 = w.add_schema("firl::msg::Control", "omgidl", "module firl { struct Control { string t; }; };");
  const uint16_t channels[3] = {w.add_channel(s1, "firl/status", "cdr", {{"partition", "firl/agent/3"}}),
                                w.add_channel(s2, "firl/control", "cdr"),
                                w.add_channel(0, "firl/raw", "")};
  for (int i = 0; i < 12; ++i) {
    std::string payload(8 + 5 * (i % 4), static_cast<char>('a' + i));
    const uint64_t t = 1000000000ull + 1000ull * static_cast<uint64_t>(i);
    w.write(channels[i % 3], t, t - 7, payload.data(), payload.size());
  }
  w.add_metadata("firl", {{"recorded/firl/status", "4"}, {"lost/firl/status", "0"}});
  w.close();
}

// An export naming `recipients`, with `features` values, serialized with its encapsulation.
std::string serialized_export(const std::vector<uint32_t>& recipients, size_t features) {
  firl::Export e;
  e.agent_id = 5;
  e.round = 12;
  e.position = {100.0, -40.0};
  e.distance = 250.0;
  e.features.assign(features, 0.5f);
  e.recipients = recipients;
  firl::msg::Export wire;
  firl::dds::to_wire(e, wire);
  std::string bytes(8 + firl::msg::Export::getCdrSerializedSize(wire), '\0');
  eprosima::fastcdr::FastBuffer buffer(bytes.data(), bytes.size());
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  wire.serialize(cdr);
  bytes.resize(cdr.getSerializedDataLength());
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR [CONFIG.yaml ...]\n", argv[0]);
    return 2;
  }
  try {
    const fs::path out = argv[1];
    for (const char* dir : {"config", "safetensors", "weights_msg", "mcap", "export"}) fs::create_directories(out / dir);

    for (int i = 2; i < argc; ++i) {
      const fs::path src = argv[i];
      fs::copy_file(src, out / "config" / (src.parent_path().filename().string() + "_" + src.filename().string()),
                    fs::copy_options::overwrite_existing);
    }
    write_file(out / "config" / "defaults.yaml", firl::config::to_yaml(firl::config::Config{}));

    const fp::Weights gnn = small_weights("gnn", "firl", 3);
    const fp::Weights mlp = small_weights("mlp", "nofield", 4);
    write_file(out / "safetensors" / "gnn.safetensors", fp::serialize_safetensors(gnn));
    write_file(out / "safetensors" / "mlp.safetensors", fp::serialize_safetensors(mlp));
    // One with the checksum fixed by the fuzzer, one carrying its own (right) checksum.
    write_file(out / "weights_msg" / "gnn.bin", firl::fuzz::encode_weights_msg(fp::to_message(gnn), true));
    write_file(out / "weights_msg" / "mlp.bin", firl::fuzz::encode_weights_msg(fp::to_message(mlp), false));

    write_mcap(out / "mcap" / "none.mcap", fr::Compression::kNone);
    write_mcap(out / "mcap" / "zstd.mcap", fr::Compression::kZstd);
    write_mcap(out / "mcap" / "lz4.mcap", fr::Compression::kLz4);

    // Exports as an agent's writer serializes them: naming some agents, and no one.
    write_file(out / "export" / "named.bin", serialized_export({3, 17, 42}, 8));
    write_file(out / "export" / "everyone.bin", serialized_export({}, 3));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
