// The MCAP container format (mcap.dev/spec, major version 0): record opcodes, the magic, the
// CRC-32 the format uses, and little-endian encoding helpers shared by the writer and the reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "protocol/crc32.hpp"

namespace firl::recorder {

// Opcodes of the MCAP records this library writes or understands.
enum class Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// The 8 bytes that open and close every MCAP file: 0x89 "MCAP" '0' "\r\n".
inline constexpr unsigned char kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr size_t kMagicSize = sizeof(kMagic);
// A record starts with its opcode (1 byte) and the length of its content (uint64).
inline constexpr size_t kRecordPrefix = 9;

// A malformed, corrupted or truncated MCAP file, or a write that failed. `offset()` is the byte
// offset in the file where the problem was found (the start of the record at fault when known).
class McapError : public std::runtime_error {
 public:
  McapError(uint64_t offset, const std::string& what)
      : std::runtime_error("offset " + std::to_string(offset) + ": " + what), offset_(offset) {}
  uint64_t offset() const { return offset_; }

 private:
  uint64_t offset_;
};

// CRC-32 (ISO-HDLC, as zlib's crc32): pass the previous result to continue over more bytes.
using firl::crc32;

// Chunk compression.
enum class Compression { kNone, kZstd, kLz4 };
// The MCAP name of a compression ("", "zstd", "lz4").
const char* compression_name(Compression c);
// Parses "none"/""/"zstd"/"lz4"; throws std::invalid_argument naming the allowed values.
Compression parse_compression(const std::string& name);

// Appends little-endian fields to a byte string.
class Encoder {
 public:
  explicit Encoder(std::string& out) : out_(out) {}
  void u8(uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(uint16_t v) { le(v, 2); }
  void u32(uint32_t v) { le(v, 4); }
  void u64(uint64_t v) { le(v, 8); }
  // MCAP string: uint32 length, then the bytes.
  void str(const std::string& s) {
    u32(static_cast<uint32_t>(s.size()));
    out_.append(s);
  }
  void raw(const void* p, size_t n) { out_.append(static_cast<const char*>(p), n); }
  size_t size() const { return out_.size(); }

 private:
  void le(uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }
  std::string& out_;
};

}  // namespace firl::recorder
