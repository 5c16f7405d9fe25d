// Fuzzes the recipient filter's reading of a serialized export (dds/recipient_filter.cpp): every
// export a writer sends to a filtering reader, and every one such a reader is handed, goes through
// it, bytes from the network. Whatever fastddsgen's own deserializer reads as an Export within the
// IDL's bounds, the filter reads alike: for its recipients only, or for everyone when it names
// none. Anything else is for everyone (the reader's deserialisation then decides).
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "dds/recipient_filter.hpp"
#include "dds/topics.hpp"
#include "fuzz/fuzz_support.hpp"

using firl::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint32_t ids[] = {0, 1, 7, 42, 1000, 0xffffffffu};
  firl::msg::Export e;
  bool parsed = size >= 4;
  if (parsed) {
    try {
      eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(const_cast<uint8_t*>(data)), size);
      eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
      cdr.read_encapsulation();
      e.deserialize(cdr);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      parsed = false;
    }
  }
  const bool bounded = parsed && e.features().size() <= firl::dds::kMaxFeatures &&
                       e.recipients().size() <= firl::dds::kMaxRecipients;
  for (uint32_t id : ids) {
    const bool is_for = firl::dds::export_is_for(data, size, id);
    if (!bounded || e.recipients().empty()) {
      require(is_for, "an export that does not parse, or names no one, is for everyone", std::to_string(id));
    } else {
      const bool named = std::find(e.recipients().begin(), e.recipients().end(), id) != e.recipients().end();
      require(is_for == named, "an export is for the agents it names", std::to_string(id));
    }
  }
  return 0;
}
