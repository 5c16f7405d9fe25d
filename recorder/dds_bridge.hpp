// Type-erased DDS endpoints for the recorder and the player: they move samples of any firl topic
// as CDR bytes (4-byte encapsulation header + CDR, MCAP's `cdr` message encoding) without knowing
// the type at compile time. The topic table maps each topic of dds/topics.hpp to its generated
// type support and its IDL type name (the MCAP schema name).
#pragma once

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace firl::recorder {

// One topic of firl and how to make its type support.
struct TopicType {
  std::string topic;      // e.g. "firl/perception"
  std::string type_name;  // e.g. "firl::msg::Perception"
  std::function<eprosima::fastdds::dds::TopicDataType*()> make;  // a new type support (caller owns)
  // Published per agent (perceptions: the receiving agent's, exports: the sender's), in a
  // partition of its own (`partition`), or with dds.scope_by topic on a topic of its own
  // (dds::agent_topic): `partition_pattern` names them for metadata, `agent_of` finds a sample's
  // agent.
  bool partitioned = false;
  std::string partition_pattern;
  std::string (*partition)(uint32_t agent) = nullptr;
  std::function<bool(const uint8_t* data, size_t size, uint32_t& agent)> agent_of;
};

// Every topic of dds/topics.hpp (kAllTopics order).
const std::vector<TopicType>& topic_types();
// The entry of `topic`, or nullptr.
const TopicType* find_topic_type(const std::string& topic);

// The IDL of every firl message type (idl/firl.idl, embedded at build time).
const std::string& firl_idl_text();

// A reader of one topic that hands each sample over as CDR bytes with its source timestamp.
// QoS: the reader profile named after the topic. `partition`: "" for the default partition,
// else a subscriber of its own in that partition (wildcards allowed, e.g. "*"). `topic_name`:
// another DDS topic than type.topic of that type (an agent's own, dds::agent_topic). Samples written by
// the participant's own writers are skipped: a recorder records the swarm, not its own status.
class RawReader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  // Called on a DDS thread: (CDR bytes, size, source timestamp in ns since the epoch).
  using Callback = std::function<void(const uint8_t*, size_t, uint64_t)>;

  RawReader(firl::dds::Participant& p, const TopicType& type, const std::string& partition, Callback cb,
            const std::string& topic_name = "");
  ~RawReader() override;
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  uint64_t received() const { return received_.load(); }
  // Samples lost (DDS sample-lost status) plus samples rejected (sample-rejected status).
  uint64_t lost() const { return lost_.load() + rejected_.load(); }
  int matched() const { return matched_.load(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& s) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastrtps::SampleRejectedStatus& s) override;

 private:
  firl::dds::Participant& participant_;
  eprosima::fastrtps::rtps::GuidPrefix_t own_;  // the participant's
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> codec_;  // our own copy for (de)serializing
  Callback callback_;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Subscriber* own_subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::atomic<uint64_t> received_{0}, lost_{0}, rejected_{0};
  std::atomic<int> matched_{0};
};

// A writer of one topic that publishes CDR bytes (as recorded). QoS: the writer profile named
// after the topic; `partition` and `topic_name` as for RawReader (no wildcards). Agents' export
// readers filter by recipient on the writer's side: its writes pass dds::FilterGate as
// dds::Writer's do.
class RawWriter : public eprosima::fastdds::dds::DataWriterListener {
 public:
  RawWriter(firl::dds::Participant& p, const TopicType& type, const std::string& partition,
            const std::string& topic_name = "");
  ~RawWriter() override;
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  // Deserializes and publishes. Returns false when the bytes are not a valid sample of the type
  // or DDS refused the write.
  bool write(const uint8_t* data, size_t size);
  int matched() const;
  bool wait_acked(double seconds);
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus&) override;

 private:
  firl::dds::Participant& participant_;
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> codec_;
  void* sample_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Publisher* own_publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

// Decodes CDR bytes of a topic into its plain message (protocol/messages.hpp). Returns false when
// the bytes are not a valid sample.
template <class M>
bool decode(const uint8_t* data, size_t size, M& out);

}  // namespace firl::recorder
