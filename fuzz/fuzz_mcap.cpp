// Fuzzes the MCAP reader (recorder/mcap_reader.cpp) in both modes: any bytes are either read or
// an McapError; whatever was read can be walked (every message byte is touched, so a reference
// out of its buffer is an AddressSanitizer report), and recovery keeps what strict reading keeps.
// Each input is also read with its CRCs zeroed, to get past them.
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

// The input with the CRC of every chunk, of the data section and of the summary set to 0 ("not
// computed", which the reader accepts): mutated inputs then also reach the parsing of a chunk's
// records instead of all stopping at its CRC check.
std::string without_crcs(std::string bytes) {
  size_t pos = fr::kMagicSize;
  while (pos < bytes.size() && bytes.size() - pos >= fr::kRecordPrefix) {
    const auto op = static_cast<fr::Op>(bytes[pos]);
    uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[pos + 1 + i])) << (8 * i);
    const size_t content = pos + fr::kRecordPrefix;
    if (len > bytes.size() - content) break;
    size_t crc_at = 0;
    if (op == fr::Op::kChunk) crc_at = content + 24;   // after start time, end time, size
    if (op == fr::Op::kDataEnd) crc_at = content;
    if (op == fr::Op::kFooter) crc_at = content + 16;  // after summary_start, summary_offset_start
    if (crc_at != 0 && crc_at + 4 <= content + len) bytes.replace(crc_at, 4, 4, '\0');
    pos = content + len;
  }
  return bytes;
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
  // Once more without the CRCs, when that changes the input.
  if (size >= fr::kMagicSize) {
    const std::string unchecked = without_crcs(bytes);
    if (unchecked != bytes) {
      try {
        walk(fr::McapReader::from_bytes(unchecked, fr::ReadMode::kStrict, "fuzz.mcap"));
      } catch (const fr::McapError&) {
      }
    }
  }
  return 0;
}
