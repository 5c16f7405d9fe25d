// CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, as zlib's crc32), used by the weights
// checksum and the MCAP files. Pass the previous result to continue over more bytes:
// crc32(b, nb, crc32(a, na)) == crc32 of a followed by b.
//
// Slicing-by-8: eight tables, eight bytes a step (the weights of a policy, 325 KB, are checked by
// every agent at every push; a byte at a time cost ~1 % of a training's CPU). crc32_bytewise is
// the one-table form, the reference the tests compare against.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace firl {

namespace crc32_detail {

using Tables = std::array<std::array<uint32_t, 256>, 8>;

// t[0] is the classic table; t[k][i] is the CRC of byte i followed by k zero bytes.
inline const Tables& tables() {
  static const Tables t = [] {
    Tables t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (size_t k = 1; k < 8; ++k)
      for (uint32_t i = 0; i < 256; ++i) t[k][i] = t[0][t[k - 1][i] & 0xFFu] ^ (t[k - 1][i] >> 8);
    return t;
  }();
  return t;
}

inline uint32_t load_le32(const unsigned char* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

}  // namespace crc32_detail

inline uint32_t crc32_bytewise(const void* data, size_t size, uint32_t previous = 0) {
  const auto& t = crc32_detail::tables()[0];
  const auto* p = static_cast<const unsigned char*>(data);
  uint32_t c = previous ^ 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = t[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

inline uint32_t crc32(const void* data, size_t size, uint32_t previous = 0) {
  const auto& t = crc32_detail::tables();
  const auto* p = static_cast<const unsigned char*>(data);
  uint32_t c = previous ^ 0xFFFFFFFFu;
  for (; size >= 8; size -= 8, p += 8) {
    const uint32_t lo = crc32_detail::load_le32(p) ^ c;
    const uint32_t hi = crc32_detail::load_le32(p + 4);
    c = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
  }
  for (; size > 0; --size, ++p) c = t[0][(c ^ *p) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace firl
