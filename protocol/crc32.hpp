// CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, as zlib's crc32), used by the weights
// checksum and the MCAP files. Pass the previous result to continue over more bytes:
// crc32(b, nb, crc32(a, na)) == crc32 of a followed by b.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace firl {

inline uint32_t crc32(const void* data, size_t size, uint32_t previous = 0) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  const auto* p = static_cast<const unsigned char*>(data);
  uint32_t c = previous ^ 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace firl
