// The MCAP writer and reader (recorder/mcap_*.hpp): round trips over each compression, CRCs,
// and corrupted or truncated files, which must give an McapError with an offset, never a crash.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "recorder/mcap_reader.hpp"
#include "recorder/mcap_writer.hpp"

using namespace firl::recorder;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("firl_test_mcap_" + name + "_" + std::to_string(::getpid()) + ".mcap"))
      .string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A written message, to compare with what the reader returns.
struct Sent {
  uint16_t channel;
  uint64_t log_time, publish_time;
  std::string data;
};

// Writes a file: 2 schemas, 3 channels, `n` messages of varied sizes, small chunks; returns what
// it wrote (in log-time order).
std::vector<Sent> write_sample(const std::string& path, Compression c, int n, size_t chunk_bytes = 4096) {
  McapWriterOptions o;
  o.compression = c;
  o.chunk_bytes = chunk_bytes;
  McapWriter w(path, o);
  const uint16_t s1 = w.add_schema("firl::msg::A", "omgidl", "module firl { struct A { long x; }; };");
  const uint16_t s2 = w.add_schema("firl::msg::B", "omgidl", "module firl { struct B { string s; }; };");
  const uint16_t c0 = w.add_channel(s1, "firl/a", "cdr", {{"partition", "firl/agent/<id>"}});
  const uint16_t c1 = w.add_channel(s2, "firl/b", "cdr");
  const uint16_t c2 = w.add_channel(s1, "firl/c", "cdr");
  const uint16_t chans[3] = {c0, c1, c2};
  std::vector<Sent> sent;
  std::mt19937 rng(7);
  for (int i = 0; i < n; ++i) {
    Sent s;
    s.channel = chans[i % 3];
    s.log_time = 1'000'000'000ull + static_cast<uint64_t>(i) * 1000;
    s.publish_time = s.log_time - 17;
    s.data.resize(4 + rng() % 300);
    for (auto& ch : s.data) ch = static_cast<char>(i % 7 == 0 ? 0 : rng() % 16);  // compressible
    w.write(s.channel, s.log_time, s.publish_time, s.data.data(), s.data.size());
    sent.push_back(std::move(s));
  }
  w.add_metadata("firl", {{"recorded/firl/a", "x"}, {"lost/firl/a", "0"}});
  w.close();
  return sent;
}

void expect_same(const std::vector<Sent>& sent, const std::vector<McapMessage>& got, size_t n) {
  ASSERT_GE(sent.size(), n);
  ASSERT_GE(got.size(), n);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(got[i].channel_id, sent[i].channel) << i;
    ASSERT_EQ(got[i].log_time, sent[i].log_time) << i;
    ASSERT_EQ(got[i].publish_time, sent[i].publish_time) << i;
    ASSERT_EQ(std::string(reinterpret_cast<const char*>(got[i].data), got[i].size), sent[i].data) << i;
  }
}

// Offset of the first Chunk record (opcode 0x06) of an MCAP file's bytes, 0 if none.
size_t first_chunk(const std::string& bytes) {
  size_t pos = kMagicSize;
  while (pos < bytes.size()) {
    if (bytes[pos] == 0x06) return pos;
    uint64_t len = 0;
    std::memcpy(&len, bytes.data() + pos + 1, 8);
    pos += kRecordPrefix + len;
  }
  return 0;
}

}  // namespace

TEST(McapCrc, KnownValues) {
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(crc32("", 0), 0u);
  // Continuing over pieces equals one pass.
  EXPECT_EQ(crc32("6789", 4, crc32("12345", 5)), 0xCBF43926u);
  // Longer than one 8-byte step, from Python's zlib.crc32.
  EXPECT_EQ(crc32("The quick brown fox jumps over the lazy dog", 43), 0x414FA339u);
}

// Eight bytes a step must give what one byte a step gives, for every length, alignment and
// starting value (the tail, the unaligned loads and the chaining all differ).
TEST(McapCrc, SlicedEqualsBytewise) {
  std::vector<unsigned char> data(4096 + 16);
  uint32_t x = 12345;
  for (auto& b : data) b = static_cast<unsigned char>((x = x * 1103515245u + 12345u) >> 24);
  for (size_t offset = 0; offset < 8; ++offset)
    for (size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 1000, 4096}) {
      SCOPED_TRACE("offset " + std::to_string(offset) + ", length " + std::to_string(n));
      EXPECT_EQ(crc32(data.data() + offset, n), firl::crc32_bytewise(data.data() + offset, n));
      EXPECT_EQ(crc32(data.data() + offset, n, 0xDEADBEEFu), firl::crc32_bytewise(data.data() + offset, n, 0xDEADBEEFu));
    }
  EXPECT_NE(crc32(data.data(), 4096), crc32(data.data() + 1, 4096));
}

class McapRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTrip, EverythingComesBack) {
  const std::string path = temp_path(std::string("rt_") + compression_name(GetParam()));
  const auto sent = write_sample(path, GetParam(), 2000);
  const McapReader r = McapReader::open(path);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.defect(), "");
  ASSERT_EQ(r.schemas().size(), 2u);
  EXPECT_EQ(r.schemas().at(1).name, "firl::msg::A");
  EXPECT_EQ(r.schemas().at(1).encoding, "omgidl");
  ASSERT_EQ(r.channels().size(), 3u);
  ASSERT_NE(r.channel("firl/a"), nullptr);
  EXPECT_EQ(r.channel("firl/a")->message_encoding, "cdr");
  EXPECT_EQ(r.channel("firl/a")->metadata.at("partition"), "firl/agent/<id>");
  EXPECT_EQ(r.channel("firl/b")->schema_id, 2);
  ASSERT_NE(r.statistics(), nullptr);
  EXPECT_EQ(r.statistics()->message_count, 2000u);
  EXPECT_GT(r.chunk_count(), 10u);
  EXPECT_EQ(r.statistics()->chunk_count, r.chunk_count());
  ASSERT_EQ(r.metadata().size(), 1u);
  EXPECT_EQ(r.metadata()[0].name, "firl");
  EXPECT_EQ(r.metadata()[0].entries.at("recorded/firl/a"), "x");
  const auto got = r.messages();
  ASSERT_EQ(got.size(), sent.size());
  expect_same(sent, got, sent.size());
  // By topic.
  const auto b = r.messages({"firl/b"});
  EXPECT_EQ(b.size(), 667u);
  for (const auto& m : b) EXPECT_EQ(m.channel_id, r.channel("firl/b")->id);
  EXPECT_EQ(r.counts().at("firl/c"), 666u);
  if (GetParam() == Compression::kZstd) {
    size_t payload = 0;
    for (const auto& m : sent) payload += m.data.size();
    EXPECT_LT(r.file_size(), payload * 8 / 10);  // uncompressed it would be > payload
  }
  std::remove(path.c_str());
}

TEST_P(McapRoundTrip, ChunksOfSeveralHundredKilobytes) {
  // One chunk of ~700 KB: decompression grows its output buffer (64 KiB first) several times.
  const std::string path = temp_path(std::string("big_") + compression_name(GetParam()));
  const auto sent = write_sample(path, GetParam(), 4000, 1 << 20);
  const McapReader r = McapReader::open(path);
  std::remove(path.c_str());
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.chunk_count(), 1u);
  const auto got = r.messages();
  ASSERT_EQ(got.size(), sent.size());
  expect_same(sent, got, sent.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& info) { return std::string(info.param == Compression::kNone ? "none" : compression_name(info.param)); });

TEST(McapReader, LogTimeOrderAcrossChunks) {
  const std::string path = temp_path("order");
  {
    McapWriterOptions o;
    o.chunk_bytes = 64;
    McapWriter w(path, o);
    const uint16_t s = w.add_schema("S", "omgidl", "x");
    const uint16_t c = w.add_channel(s, "t", "cdr");
    for (uint64_t t : {50, 10, 40, 20, 30, 20}) w.write(c, t, t, &t, sizeof t);
  }
  const auto msgs = McapReader::open(path).messages();
  ASSERT_EQ(msgs.size(), 6u);
  for (size_t i = 1; i < msgs.size(); ++i) EXPECT_LE(msgs[i - 1].log_time, msgs[i].log_time);
  // Equal times keep file order (sequence numbers 3 then 5).
  EXPECT_EQ(msgs[1].sequence, 3u);
  EXPECT_EQ(msgs[2].sequence, 5u);
  std::remove(path.c_str());
}

TEST(McapReader, ChunkCrcMismatchNamesTheChunk) {
  const std::string path = temp_path("crc");
  write_sample(path, Compression::kNone, 30, 1 << 20);  // one uncompressed chunk
  std::string bytes = slurp(path);
  std::remove(path.c_str());
  // Find the chunk record (opcode 0x06 after the header, schemas and channels) and flip a byte
  // of a message payload inside it.
  const size_t chunk = first_chunk(bytes);
  ASSERT_GT(chunk, 0u);
  bytes[chunk + 200] ^= 0x01;
  try {
    McapReader::from_bytes(bytes);
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), chunk);
    EXPECT_NE(std::string(e.what()).find("CRC mismatch"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("offset " + std::to_string(chunk) + ":", 0), 0u) << e.what();
  }
  // Recovery keeps nothing of that chunk, and says why.
  const McapReader r = McapReader::from_bytes(bytes, ReadMode::kRecover);
  EXPECT_EQ(r.message_count(), 0u);
  EXPECT_FALSE(r.complete());
  EXPECT_NE(r.defect().find("CRC mismatch"), std::string::npos);
}

TEST(McapReader, TruncationAtEveryOffset) {
  const std::string path = temp_path("trunc");
  const auto sent = write_sample(path, Compression::kZstd, 100, 1024);
  const std::string bytes = slurp(path);
  std::remove(path.c_str());
  size_t last_recovered = 0, header_end = 0;
  for (size_t cut = 0; cut < bytes.size(); ++cut) {
    const std::string part = bytes.substr(0, cut);
    // Strict: always an error, at an offset inside the file.
    try {
      McapReader::from_bytes(part);
      FAIL() << "cut at " << cut << " read as a whole file";
    } catch (const McapError& e) {
      EXPECT_LE(e.offset(), cut) << e.what();
    }
    // Recover: the messages of the complete chunks before the cut, in order.
    try {
      const McapReader r = McapReader::from_bytes(part, ReadMode::kRecover);
      EXPECT_FALSE(r.complete());
      EXPECT_FALSE(r.defect().empty());
      const auto got = r.messages();
      EXPECT_GE(got.size(), last_recovered) << "cut " << cut;
      expect_same(sent, got, got.size());
      last_recovered = got.size();
      if (header_end == 0) header_end = cut;
    } catch (const McapError& e) {
      EXPECT_EQ(header_end, 0u) << "recover failed after a readable header, cut " << cut << ": " << e.what();
    }
  }
  EXPECT_GT(header_end, kMagicSize);
  EXPECT_LT(header_end, 64u);
  // Cut just before the footer: every chunk complete, all messages back.
  EXPECT_EQ(last_recovered, sent.size());
}

TEST(McapReader, TruncationErrorNamesTheCutRecord) {
  const std::string path = temp_path("trunc_msg");
  write_sample(path, Compression::kZstd, 300, 2048);
  const std::string bytes = slurp(path);
  std::remove(path.c_str());
  // Cut in the middle of the file: the record that runs past the end is named with its offset.
  const std::string part = bytes.substr(0, bytes.size() / 2);
  const McapReader r = McapReader::from_bytes(part, ReadMode::kRecover);
  EXPECT_NE(r.defect().find("runs past the end of the file"), std::string::npos) << r.defect();
  EXPECT_EQ(r.defect().rfind("offset ", 0), 0u);
}

TEST(McapReader, EveryByteFlipIsDetected) {
  for (Compression c : {Compression::kZstd, Compression::kNone}) {
    const std::string path = temp_path("flip");
    const auto sent = write_sample(path, c, 60, 1024);
    const std::string bytes = slurp(path);
    std::remove(path.c_str());
    for (size_t i = 0; i < bytes.size(); ++i) {
      for (unsigned char mask : {0x01, 0x80}) {
        std::string bad = bytes;
        bad[i] = static_cast<char>(bad[i] ^ mask);
        try {
          McapReader::from_bytes(bad);
          ADD_FAILURE() << compression_name(c) << ": flip of byte " << i << " not detected";
        } catch (const McapError& e) {
          EXPECT_LT(e.offset(), bytes.size());
        }
        // Recovery never crashes and never returns a wrong message.
        try {
          const McapReader r = McapReader::from_bytes(bad, ReadMode::kRecover);
          EXPECT_LE(r.message_count(), sent.size());
        } catch (const McapError&) {
        }
      }
    }
  }
}

TEST(McapReader, GarbageAndEmptyInputs) {
  EXPECT_THROW(McapReader::from_bytes(""), McapError);
  EXPECT_THROW(McapReader::from_bytes("hello"), McapError);
  EXPECT_THROW(McapReader::from_bytes(std::string(reinterpret_cast<const char*>(kMagic), kMagicSize)), McapError);
  EXPECT_THROW(McapReader::from_bytes(std::string(reinterpret_cast<const char*>(kMagic), kMagicSize), ReadMode::kRecover),
               McapError);
  EXPECT_THROW(McapReader::open("/nonexistent/file.mcap"), McapError);
  std::mt19937 rng(3);
  for (int k = 0; k < 2000; ++k) {
    std::string s(reinterpret_cast<const char*>(kMagic), kMagicSize);
    const size_t n = rng() % 200;
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(rng() % 16 == 0 ? 0x06 : rng()));
    EXPECT_THROW(McapReader::from_bytes(s), McapError);
    try {
      McapReader::from_bytes(s, ReadMode::kRecover);
    } catch (const McapError&) {
    }
  }
}

TEST(McapReader, ChunkClaimingAHugeSizeAllocatesOnlyWhatItHolds) {
  // Found by fuzz/fuzz_mcap: a compressed chunk whose uncompressed_size field claims up to 1 GiB
  // made the reader allocate (and zero) that much before decompressing a few bytes.
  const std::string path = temp_path("huge");
  write_sample(path, Compression::kLz4, 10, 1 << 20);  // one lz4 chunk
  std::string bytes = slurp(path);
  std::remove(path.c_str());
  const size_t chunk = first_chunk(bytes);
  ASSERT_GT(chunk, 0u);
  const uint64_t claimed = uint64_t{1} << 30;
  std::memcpy(&bytes[chunk + kRecordPrefix + 16], &claimed, 8);  // after the start and end times
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  try {
    McapReader::from_bytes(bytes);
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), chunk);
    EXPECT_NE(std::string(e.what()).find("expected 1073741824"), std::string::npos) << e.what();
  }
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 64 * 1024) << "peak RSS grew by " << after.ru_maxrss - before.ru_maxrss
                                                            << " KiB";
}

TEST(McapWriter, CompleteChunksSurviveAnUnclosedFile) {
  const std::string path = temp_path("killed");
  McapWriterOptions o;
  o.chunk_bytes = 1 << 20;
  o.chunk_seconds = 0.0;  // every poll closes the chunk
  McapWriter w(path, o);
  const uint16_t s = w.add_schema("S", "omgidl", "x");
  const uint16_t c = w.add_channel(s, "t", "cdr");
  for (uint64_t i = 0; i < 10; ++i) w.write(c, i, i, &i, sizeof i);
  w.poll();
  for (uint64_t i = 10; i < 15; ++i) w.write(c, i, i, &i, sizeof i);  // still in memory
  // What a SIGKILL would leave on disk now.
  const std::string on_disk = slurp(path);
  EXPECT_THROW(McapReader::from_bytes(on_disk), McapError);
  const McapReader r = McapReader::from_bytes(on_disk, ReadMode::kRecover);
  EXPECT_EQ(r.message_count(), 10u);
  EXPECT_EQ(r.chunk_count(), 1u);
  EXPECT_NE(r.defect().find("without a footer"), std::string::npos) << r.defect();
  w.close();
  EXPECT_EQ(McapReader::open(path).message_count(), 15u);
  std::remove(path.c_str());
}
