// Unit tests of firl_policy: spec layout, checksum and messages, safetensors files (round trip and
// every kind of corruption), and EigenQNet against a direct reference of its formulas, and bit for
// bit the same whatever thread runs it and wherever its buffers lie.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"

namespace fp = firl::policy;

namespace {

fp::Weights random_weights(const fp::Spec& spec, uint64_t seed, float scale = 0.2f) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
  fp::Weights w;
  w.version = 7;
  w.spec = spec;
  for (const auto& [name, shape] : fp::expected_tensors(spec)) {
    firl::Tensor t;
    t.name = name;
    t.shape = shape;
    size_t n = 1;
    for (auto d : shape) n *= d;
    t.data.resize(n);
    for (auto& v : t.data) v = u(rng);
    w.tensors.push_back(std::move(t));
  }
  return w;
}

fp::Spec small_spec(const std::string& arch) {
  fp::Spec s;
  s.arch = arch;
  s.hidden = 16;
  s.hidden2 = 8;
  s.actions = 5;
  return s;
}

void put_u64(std::string& s, uint64_t v) {
  for (int i = 0; i < 8; ++i) s[static_cast<size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

// Rebuilds a file from an edited JSON header and the original data buffer.
std::string with_header(const std::string& file, const std::string& header) {
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<unsigned char>(file[i])) << (8 * i);
  std::string out(8, '\0');
  put_u64(out, header.size());
  return out + header + file.substr(8 + n);
}

std::string header_of(const std::string& file) {
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<unsigned char>(file[i])) << (8 * i);
  return file.substr(8, n);
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

void expect_rejected(const std::string& bytes, const std::string& what) {
  try {
    fp::parse_safetensors(bytes, "test.safetensors");
    ADD_FAILURE() << "accepted: " << what;
  } catch (const fp::PolicyError& e) {
    EXPECT_NE(std::string(e.what()).find("test.safetensors"), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not a PolicyError: " << e.what();
  }
}

}  // namespace

TEST(PolicySpec, ExpectedTensorsAndDescribe) {
  fp::Spec s;
  EXPECT_EQ(s.describe(), "gnn/firl in=3 hidden=256,256 actions=54");
  const auto gnn = fp::expected_tensors(s);
  ASSERT_EQ(gnn.size(), 8u);
  EXPECT_EQ(gnn[0].first, "conv.lin.weight");
  EXPECT_EQ(gnn[0].second, (std::vector<uint32_t>{256, 3}));
  EXPECT_EQ(gnn[6].second, (std::vector<uint32_t>{54, 256}));
  s.arch = "mlp";
  EXPECT_EQ(fp::expected_tensors(s).size(), 6u);
  s.arch = "cnn";
  EXPECT_THROW(fp::expected_tensors(s), fp::PolicyError);
}

TEST(PolicyWeights, ValidateAndAt) {
  auto w = random_weights(small_spec("gnn"), 1);
  EXPECT_NO_THROW(fp::validate(w));
  EXPECT_EQ(w.at("l1.bias").shape, (std::vector<uint32_t>{8}));
  EXPECT_THROW(w.at("nope"), fp::PolicyError);
  auto bad = w;
  bad.tensors[2].data[3] = std::nanf("");
  EXPECT_THROW(fp::validate(bad), fp::PolicyError);
  bad = w;
  bad.tensors[4].shape = {8, 15};
  EXPECT_THROW(fp::validate(bad), fp::PolicyError);
  bad = w;
  std::swap(bad.tensors[0], bad.tensors[1]);
  EXPECT_THROW(fp::validate(bad), fp::PolicyError);
}

TEST(PolicyMessage, RoundTripAndRejections) {
  const auto w = random_weights(small_spec("gnn"), 2);
  const auto msg = fp::to_message(w);
  EXPECT_EQ(msg.checksum, fp::checksum(msg));
  const auto back = fp::from_message(msg);
  EXPECT_EQ(back.spec, w.spec);
  EXPECT_EQ(back.version, w.version);
  ASSERT_EQ(back.tensors.size(), w.tensors.size());
  for (size_t i = 0; i < w.tensors.size(); ++i) EXPECT_EQ(back.tensors[i].data, w.tensors[i].data);

  // Any change of data, name, version or arch changes the checksum.
  auto bad = msg;
  bad.tensors[3].data[0] += 1e-3f;
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
  bad = msg;
  bad.version += 1;
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
  // Wrong arch with a correct checksum.
  bad = msg;
  bad.arch = "mlp";
  bad.checksum = fp::checksum(bad);
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
  bad.arch = "transformer";
  bad.checksum = fp::checksum(bad);
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
  // Wrong shape with a correct checksum.
  bad = msg;
  bad.tensors[5].shape = {7};
  bad.tensors[5].data.resize(7);
  bad.checksum = fp::checksum(bad);
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
  // Missing tensor.
  bad = msg;
  bad.tensors.pop_back();
  bad.checksum = fp::checksum(bad);
  EXPECT_THROW(fp::from_message(bad), fp::PolicyError);
}

TEST(PolicyMessage, ChecksumIsCrc32) {
  // Framing: u32 version, length-prefixed arch and feature set, u32 tensor count, then per
  // tensor a length-prefixed name, u32 rank, dims, u32 value count and the float32 bytes, all
  // little-endian. Expected value from Python: zlib.crc32 of those bytes.
  firl::WeightsMsg m;
  m.version = 5;
  m.arch = "gnn";
  m.feature_set = "firl";
  m.tensors.push_back(firl::Tensor{"a", {2}, {1.0f, 2.0f}});
  EXPECT_EQ(fp::checksum(m), 0x89b75ec4u);
}

TEST(Safetensors, RoundTripFileAndLayout) {
  for (const char* arch : {"gnn", "mlp"}) {
    const auto w = random_weights(small_spec(arch), 3);
    const std::string path = ::testing::TempDir() + "/firl_policy_" + arch + ".safetensors";
    fp::save_safetensors(path, w);
    const auto back = fp::load_safetensors(path);
    EXPECT_EQ(back.spec, w.spec);
    EXPECT_EQ(back.version, 7u);
    ASSERT_EQ(back.tensors.size(), w.tensors.size());
    for (size_t i = 0; i < w.tensors.size(); ++i) {
      EXPECT_EQ(back.tensors[i].name, w.tensors[i].name);
      EXPECT_EQ(back.tensors[i].data, w.tensors[i].data);
    }
    // The safetensors framing: header length, JSON, aligned data buffer, no temp file left.
    const std::string bytes = fp::serialize_safetensors(w);
    const std::string header = header_of(bytes);
    EXPECT_EQ((8 + header.size()) % 8, 0u);
    EXPECT_EQ(header.front(), '{');
    EXPECT_NE(header.find("\"__metadata__\""), std::string::npos);
    EXPECT_NE(header.find("\"dtype\":\"F32\""), std::string::npos);
    std::ifstream tmp(path + ".tmp");
    EXPECT_FALSE(tmp.good());
    std::remove(path.c_str());
  }
  EXPECT_THROW(fp::load_safetensors("/nonexistent/dir/x.safetensors"), fp::PolicyError);
  EXPECT_THROW(fp::save_safetensors("/nonexistent/dir/x.safetensors",
                                    random_weights(small_spec("gnn"), 3)),
               fp::PolicyError);
}

TEST(Safetensors, TruncatedAnywhereIsPolicyError) {
  const std::string good = fp::serialize_safetensors(random_weights(small_spec("gnn"), 4));
  ASSERT_NO_THROW(fp::parse_safetensors(good, "test.safetensors"));
  for (size_t cut = 0; cut < good.size(); ++cut) expect_rejected(good.substr(0, cut), "cut " + std::to_string(cut));
  expect_rejected(good + "x", "trailing byte");
}

TEST(Safetensors, FlippedBytesNeverCrash) {
  const std::string good = fp::serialize_safetensors(random_weights(small_spec("mlp"), 5));
  const size_t header_end = 8 + header_of(good).size();
  std::mt19937_64 rng(9);
  // Every byte of the length and the header, each flipped in a few ways: either rejected with a
  // PolicyError or (if the JSON still means the same, e.g. a space) accepted, never a crash.
  for (size_t i = 0; i < header_end; ++i) {
    for (unsigned char mask : {0x01, 0x20, 0x80, 0xFF}) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      try {
        fp::parse_safetensors(bad, "test.safetensors");
      } catch (const fp::PolicyError&) {
      } catch (const std::exception& e) {
        ADD_FAILURE() << "byte " << i << " mask " << int(mask) << ": " << e.what();
      }
    }
  }
  // Header length too large, too small, zero, huge.
  for (uint64_t n : {uint64_t{0}, uint64_t{1}, uint64_t{header_end}, uint64_t{1} << 40, ~uint64_t{0}}) {
    std::string bad = good;
    put_u64(bad, n);
    expect_rejected(bad, "header length " + std::to_string(n));
  }
}

TEST(Safetensors, SemanticCorruptionsArePolicyErrors) {
  const std::string good = fp::serialize_safetensors(random_weights(small_spec("gnn"), 6));
  const std::string h = header_of(good);
  // Wrong dtype.
  expect_rejected(with_header(good, replace_once(h, "\"F32\"", "\"F16\"")), "dtype F16");
  expect_rejected(with_header(good, replace_once(h, "\"F32\"", "\"BF16\"")), "dtype BF16");
  // Bad JSON.
  expect_rejected(with_header(good, h.substr(0, h.size() / 2)), "half header");
  expect_rejected(with_header(good, "[1,2,3]"), "array header");
  expect_rejected(with_header(good, "{}"), "empty header");
  // A number too large for a double (found by fuzz/fuzz_safetensors): nlohmann's out_of_range.
  expect_rejected(with_header(good, replace_once(h, "{", "{\"x\":1e999,")), "number overflow");
  // Missing metadata, or a metadata key.
  expect_rejected(with_header(good, replace_once(h, "\"__metadata__\"", "\"__metadatx__\"")), "no metadata");
  expect_rejected(with_header(good, replace_once(h, "\"hidden2\"", "\"hidden3\"")), "no hidden2");
  expect_rejected(with_header(good, replace_once(h, "\"arch\":\"gnn\"", "\"arch\":\"cnn\"")), "arch cnn");
  expect_rejected(with_header(good, replace_once(h, "\"version\":\"7\"", "\"version\":\"-7\"")), "version -7");
  expect_rejected(with_header(good, replace_once(h, "\"version\":\"7\"", "\"version\":7")), "version number");
  // Offsets out of range, overlapping, leaving holes.
  expect_rejected(with_header(good, replace_once(h, "\"data_offsets\":[0,", "\"data_offsets\":[4,")), "shifted begin");
  expect_rejected(with_header(good, replace_once(h, "\"data_offsets\":[0,192]", "\"data_offsets\":[0,999999]")), "end out of range");
  // Shape vs byte count; shape vs spec.
  expect_rejected(with_header(good, replace_once(h, "\"shape\":[16,3]", "\"shape\":[16,4]")), "shape bytes");
  expect_rejected(with_header(good, replace_once(h, "\"shape\":[16,3]", "\"shape\":[48]")), "shape rank");
  // Spec in metadata disagreeing with the tensors.
  expect_rejected(with_header(good, replace_once(h, "\"hidden\":\"16\"", "\"hidden\":\"17\"")), "hidden 17");
  // A renamed tensor.
  expect_rejected(with_header(good, replace_once(h, "\"conv.att_l\"", "\"conv.att_x\"")), "renamed");
  // Non-finite data.
  std::string nan = good;
  const float q = std::nanf("");
  std::memcpy(&nan[8 + h.size()], &q, 4);
  expect_rejected(nan, "nan");
}

TEST(Safetensors, OverlappingOffsetsRejected) {
  // Two tensors of the same byte count exchanging offsets is legal; pointing both at one is not.
  const std::string good = fp::serialize_safetensors(random_weights(small_spec("gnn"), 7));
  std::string h = header_of(good);
  // conv.att_l and conv.att_r are both 16 floats = 64 bytes, at [192,256] and [256,320].
  ASSERT_NE(h.find("[256,320]"), std::string::npos) << h;
  expect_rejected(with_header(good, replace_once(h, "[256,320]", "[192,256]")), "overlap");
}

// Direct, loop-by-loop reference of the GNN forward on one node (double precision).
std::vector<double> reference_gnn(const fp::Weights& w, const std::vector<std::vector<float>>& x) {
  const auto& s = w.spec;
  const auto& W = w.at("conv.lin.weight").data;
  const auto& al = w.at("conv.att_l").data;
  const auto& ar = w.at("conv.att_r").data;
  const auto& bias = w.at("conv.bias").data;
  std::vector<std::vector<double>> h(x.size(), std::vector<double>(s.hidden));
  for (size_t j = 0; j < x.size(); ++j)
    for (uint32_t o = 0; o < s.hidden; ++o)
      for (uint32_t c = 0; c < s.in; ++c) h[j][o] += W[o * s.in + c] * x[j][c];
  std::vector<double> a(x.size());
  double m = -1e300;
  for (size_t j = 0; j < x.size(); ++j) {
    double logit = 0, sl = 0, sr = 0;
    for (uint32_t o = 0; o < s.hidden; ++o) {
      logit += h[0][o] * h[j][o];
      sl += h[j][o] * al[o];
      sr += h[0][o] * ar[o];
    }
    double v = (sl + sr) / (1 + std::exp(-logit));
    a[j] = v > 0 ? v : 0.2 * v;
    m = std::max(m, a[j]);
  }
  double tot = 0;
  for (auto& v : a) tot += (v = std::exp(v - m));
  std::vector<double> z(s.hidden);
  for (uint32_t o = 0; o < s.hidden; ++o) {
    for (size_t j = 0; j < x.size(); ++j) z[o] += a[j] / tot * h[j][o];
    z[o] = std::max(0.0, z[o] + bias[o]);
  }
  auto dense = [&](const std::string& l, const std::vector<double>& v, bool relu) {
    const auto& wt = w.at(l + ".weight");
    const auto& b = w.at(l + ".bias").data;
    std::vector<double> out(wt.shape[0]);
    for (uint32_t r = 0; r < wt.shape[0]; ++r) {
      double acc = b[r];
      for (uint32_t c = 0; c < wt.shape[1]; ++c) acc += wt.data[r * wt.shape[1] + c] * v[c];
      out[r] = relu ? std::max(0.0, acc) : acc;
    }
    return out;
  };
  return dense("l2", dense("l1", z, true), false);
}

TEST(EigenQNet, MatchesReferenceFormula) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  const auto w = random_weights(small_spec("gnn"), 8, 0.8f);
  fp::EigenQNet net(w);
  EXPECT_EQ(net.version(), 7u);
  for (size_t n = 0; n <= 9; ++n) {
    std::vector<std::vector<float>> x(n + 1, std::vector<float>(3));
    for (auto& r : x)
      for (auto& v : r) v = u(rng);
    std::vector<const std::vector<float>*> nb;
    for (size_t j = 1; j <= n; ++j) nb.push_back(&x[j]);
    const auto q = net.q_values(x[0], nb);
    const auto ref = reference_gnn(w, x);
    ASSERT_EQ(q.size(), 5u);
    for (size_t k = 0; k < q.size(); ++k) EXPECT_NEAR(q[k], ref[k], 1e-5) << n << " " << k;
  }
  EXPECT_THROW(net.q_values({1.0f, 2.0f}, {}), std::invalid_argument);
  fp::Weights bad = w;
  bad.tensors[0].data[0] = INFINITY;
  EXPECT_THROW(fp::EigenQNet{bad}, fp::PolicyError);
}

// A decision is the same bit for bit on every thread and at every address of its inputs and
// output: an agent decides on its DDS receive thread (agent.round_thread dds), and in-process on
// the coordinator's thread, and deterministic training needs both to agree. Eigen may peel the
// unaligned head of a vectorised loop off into scalar code, where a buffer's address modulo the
// packet size would change the rounding: this checks that no buffer's address does.
TEST(EigenQNet, SameBitsOnEveryThreadAndAddress) {
  for (const char* arch : {"gnn", "mlp"}) {
    fp::Spec spec;  // the case study's: in 3, hidden 256, 256, 54 actions
    spec.arch = arch;
    const auto w = random_weights(spec, 21, 0.3f);
    const fp::EigenQNet net(w);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(-2, 2);
    std::vector<std::vector<float>> x(10, std::vector<float>(3));
    for (auto& r : x)
      for (auto& v : r) v = u(rng);
    std::vector<std::vector<float>> want;  // on this thread, by the vector API, 0..9 neighbours
    for (size_t n = 0; n < x.size(); ++n) {
      std::vector<const std::vector<float>*> nb;
      for (size_t j = 1; j <= n; ++j) nb.push_back(&x[j]);
      want.push_back(net.q_values(x[0], nb));
    }
    const auto same = [&](const float* q, size_t n) {
      return std::memcmp(q, want[n].data(), want[n].size() * sizeof(float)) == 0;
    };
    // Inputs and output at every float offset of a buffer.
    for (size_t off = 0; off < 16; ++off)
      for (size_t n = 0; n < x.size(); ++n) {
        std::vector<float> self(off + 3), nbs(off + 3 * n), out(off + spec.actions);
        std::copy(x[0].begin(), x[0].end(), self.begin() + off);
        for (size_t j = 1; j <= n; ++j) std::copy(x[j].begin(), x[j].end(), nbs.begin() + off + 3 * (j - 1));
        net.q_values(self.data() + off, nbs.data() + off, n, out.data() + off);
        EXPECT_TRUE(same(out.data() + off, n)) << arch << ": offset " << off << ", " << n << " neighbours";
      }
    // Threads whose heaps lie elsewhere, shifted by allocations of their own first.
    for (size_t shift = 0; shift < 8; ++shift) {
      bool all = true;
      std::thread([&] {
        std::vector<std::vector<char>> junk;
        for (size_t i = 0; i <= shift; ++i) junk.emplace_back(4 * shift + 3 + 40 * i);
        for (size_t n = 0; n < x.size(); ++n) {
          std::vector<const std::vector<float>*> nb;
          for (size_t j = 1; j <= n; ++j) nb.push_back(&x[j]);
          all = all && same(net.q_values(x[0], nb).data(), n);
        }
      }).join();
      EXPECT_TRUE(all) << arch << ": thread " << shift;
    }
  }
}
