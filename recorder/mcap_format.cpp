#include "recorder/mcap_format.hpp"

namespace firl::recorder {

const char* compression_name(Compression c) {
  switch (c) {
    case Compression::kNone: return "";
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
  }
  return "";
}

Compression parse_compression(const std::string& name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  throw std::invalid_argument("compression '" + name + "': expected none, zstd or lz4");
}

}  // namespace firl::recorder
