// Fuzzes the MCAP reader (recorder/mcap_reader.cpp) in both modes: any bytes are either read or
// an McapError; whatever was read can be walked (every message byte is touched, so a reference
// out of its buffer is an AddressSanitizer report), and recovery keeps what strict reading keeps.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_support.hpp"
#include "recorder/mcap_reader.hpp"

namespace fr = firl::recorder;
using firl::fuzz::require;

namespace {

// Walks everything the reader offers; returns the number of messages.
size_t walk(const fr::McapReader& r) {
  size_t n = 0;
  for (const fr::McapMessage& m : r.messages()) {
    // The copy reads every byte of the payload (checked by AddressSanitizer).
    const std::string payload(reinterpret_cast<const char*>(m.data), m.size);
    require(payload.size() == m.size, "a message's payload can be read");
    require(r.channels().count(m.channel_id) == 1, "a message's channel is known");
    ++n;
  }
  uint64_t counted = 0;
  for (const auto& [topic, count] : r.counts()) {
    require(r.channel(topic) != nullptr, "a counted topic has a channel");
    counted += count;
  }
  require(counted == n && n == r.message_count(), "counts() adds up to the messages");
  for (const auto& [id, c] : r.channels())
    require(c.schema_id == 0 || r.schema(c.schema_id) != nullptr, "a channel's schema is known");
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  size_t strict_messages = 0;
  bool strict_ok = false;
  try {
    const fr::McapReader r = fr::McapReader::from_bytes(bytes, fr::ReadMode::kStrict, "fuzz.mcap");
    require(r.complete() && r.defect().empty(), "a strict read is complete");
    strict_messages = walk(r);
    strict_ok = true;
  } catch (const fr::McapError&) {
  }
  try {
    const fr::McapReader r = fr::McapReader::from_bytes(bytes, fr::ReadMode::kRecover, "fuzz.mcap");
    require(r.complete() == r.defect().empty(), "a recovered read is complete or names its defect");
    const size_t n = walk(r);
    if (strict_ok) require(r.complete() && n == strict_messages, "recovery keeps what strict reading keeps");
  } catch (const fr::McapError&) {
    require(!strict_ok, "recovery reads what strict reading reads");
  }
  return 0;
}
