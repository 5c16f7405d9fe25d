// Shared by the fuzz targets and the seed writer: a failed property check that aborts (so that
// libFuzzer keeps the input), and the byte form the weights-message fuzzer decodes a WeightsMsg
// from (the DDS layer hands from_message a WeightsMsg; this is a compact stand-in for the wire).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "protocol/messages.hpp"

namespace firl::fuzz {

// Aborts with `what` when `ok` is false: a property of the code under test does not hold.
inline void require(bool ok, const char* what, const std::string& detail = "") {
  if (ok) return;
  std::fprintf(stderr, "fuzz property violated: %s %s\n", what, detail.c_str());
  std::abort();
}

// Little-endian fields from the fuzzer's bytes; past the end every field reads as zero.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint64_t le(int bytes) {
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(pos_ < size_ ? data_[pos_++] : 0) << (8 * i);
    return v;
  }
  std::string str() {
    const size_t n = std::min<size_t>(le(1), size_ - pos_);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  size_t remaining() const { return size_ - pos_; }
  float f32() {
    const uint32_t bits = static_cast<uint32_t>(le(4));
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

inline void put_le(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
inline void put_str(std::string& out, const std::string& s) {
  put_le(out, s.size(), 1);
  out += s.substr(0, 255);
}

// The byte form of a weights message (all little-endian):
//   u8 flags (bit 0: replace the checksum by the right one, so mutations get past the CRC check)
//   u32 checksum, u32 version, str arch, str feature_set, u8 tensor count, then per tensor:
//   str name, u8 rank, u32 dims[rank], u32 value count, f32 values[count].
// str is a u8 length and the bytes. Values stop where the input ends: the decoder never
// allocates more than the input holds.
inline std::string encode_weights_msg(const WeightsMsg& m, bool fix_checksum) {
  std::string out;
  put_le(out, fix_checksum ? 1 : 0, 1);
  put_le(out, m.checksum, 4);
  put_le(out, m.version, 4);
  put_str(out, m.arch);
  put_str(out, m.feature_set);
  put_le(out, m.tensors.size(), 1);
  for (const Tensor& t : m.tensors) {
    put_str(out, t.name);
    put_le(out, t.shape.size(), 1);
    for (uint32_t d : t.shape) put_le(out, d, 4);
    put_le(out, t.data.size(), 4);
    for (float f : t.data) {
      uint32_t bits;
      std::memcpy(&bits, &f, sizeof bits);
      put_le(out, bits, 4);
    }
  }
  return out;
}

// Decodes that form; `fix_checksum` receives flag bit 0.
inline WeightsMsg decode_weights_msg(const uint8_t* data, size_t size, bool& fix_checksum) {
  ByteReader in(data, size);
  WeightsMsg m;
  fix_checksum = (in.le(1) & 1u) != 0;
  m.checksum = static_cast<uint32_t>(in.le(4));
  m.version = static_cast<uint32_t>(in.le(4));
  m.arch = in.str();
  m.feature_set = in.str();
  const size_t tensors = in.le(1);
  for (size_t i = 0; i < tensors && in.remaining() > 0; ++i) {
    Tensor t;
    t.name = in.str();
    const size_t rank = in.le(1);
    for (size_t k = 0; k < rank && in.remaining() > 0; ++k) t.shape.push_back(static_cast<uint32_t>(in.le(4)));
    const uint64_t count = in.le(4);
    for (uint64_t k = 0; k < count && in.remaining() >= 4; ++k) t.data.push_back(in.f32());
    m.tensors.push_back(std::move(t));
  }
  return m;
}

}  // namespace firl::fuzz
