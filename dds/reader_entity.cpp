#include "dds/reader_entity.hpp"

#include "dds/topics.hpp"

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <array>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <vector>

namespace firl::dds {

bool shared_reader_ids_on() {
  static const bool on = [] {
    const char* v = std::getenv("FIRL_SHARED_READER_IDS");
    return v != nullptr && std::strcmp(v, "1") == 0;
  }();
  return on;
}

std::optional<int16_t> shared_reader_entity_id(const std::string& topic) {
  static const std::string kPrefix = std::string(TopicTraits<Export>::kName) + "/";  // agent_topic<Export>(id) less the id
  if (topic.size() <= kPrefix.size() || topic.compare(0, kPrefix.size(), kPrefix) != 0) return std::nullopt;
  const std::string digits = topic.substr(kPrefix.size());
  if (digits.size() > 5 || (digits.size() > 1 && digits[0] == '0')) return std::nullopt;
  uint32_t id = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    id = id * 10 + static_cast<uint32_t>(c - '0');
  }
  if (id >= kSharedReaderIds) return std::nullopt;
  return static_cast<int16_t>(kSharedReaderBase + static_cast<int>(id));
}

namespace {
// Whether no reader of `subscriber`'s participant has taken shared id `id` before: it is then taken.
// A reader made again takes Fast DDS's numbering, a GUID of its own: with the former one again, 5
// of 14 swarms of 25 agents through the discovery server stalled, an agent waiting out the export
// deadline every round for a neighbour whose writer sent it nothing (none of 12 with this; session
// 27). A participant's GUID prefix names it for as long as it lives.
bool first_take(eprosima::fastdds::dds::Subscriber* subscriber, int16_t id) {
  static std::mutex mu;
  static std::map<std::array<uint8_t, 12>, std::set<int16_t>> taken;
  std::array<uint8_t, 12> prefix{};
  const auto& p = subscriber->get_participant()->guid().guidPrefix.value;
  static_assert(sizeof(p) == 12);
  std::memcpy(prefix.data(), p, prefix.size());
  std::lock_guard<std::mutex> lock(mu);
  return taken[prefix].insert(id).second;
}

// A reader of `subscriber` holds entity id `id` already (one of the topic being made again): Fast
// DDS would refuse another, and log an error saying so.
bool taken_in(eprosima::fastdds::dds::Subscriber* subscriber, int16_t id) {
  std::vector<eprosima::fastdds::dds::DataReader*> readers;
  if (subscriber->get_datareaders(readers) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) return false;
  const auto n = static_cast<uint32_t>(id);
  for (const eprosima::fastdds::dds::DataReader* r : readers) {
    const auto& e = r->guid().entityId.value;
    if (e[0] == static_cast<uint8_t>(n >> 16) && e[1] == static_cast<uint8_t>(n >> 8) && e[2] == static_cast<uint8_t>(n)) return true;
  }
  return false;
}
}  // namespace

eprosima::fastdds::dds::DataReader* create_reader_with_shared_id(eprosima::fastdds::dds::Subscriber* subscriber,
                                                                 eprosima::fastdds::dds::TopicDescription* topic,
                                                                 eprosima::fastdds::dds::DataReaderQos qos,
                                                                 eprosima::fastdds::dds::DataReaderListener* listener,
                                                                 const std::string& topic_name) {
  namespace fdds = eprosima::fastdds::dds;
  const std::optional<int16_t> shared = shared_reader_ids_on() ? shared_reader_entity_id(topic_name) : std::nullopt;
  if (shared && first_take(subscriber, *shared) && !taken_in(subscriber, *shared)) {
    qos.endpoint().entity_id = *shared;
    if (fdds::DataReader* r = subscriber->create_datareader(topic, qos, listener, fdds::StatusMask::all())) return r;
  }
  qos.endpoint().entity_id = -1;  // Fast DDS's numbering: each try takes the next id
  for (int attempt = 0; attempt < 3; ++attempt)
    if (fdds::DataReader* r = subscriber->create_datareader(topic, qos, listener, fdds::StatusMask::all())) return r;
  return nullptr;
}

}  // namespace firl::dds
