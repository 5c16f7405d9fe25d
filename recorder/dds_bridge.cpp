#include "recorder/dds_bridge.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/reader_entity.hpp"
#include "dds/recipient_filter.hpp"
#include "dds/topics.hpp"

namespace firl::recorder {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
template <class M>
TopicType entry() {
  using Traits = firl::dds::TopicTraits<M>;
  TopicType t;
  t.topic = Traits::kName;
  t.make = [] { return static_cast<fdds::TopicDataType*>(new typename Traits::PubSub()); };
  std::unique_ptr<fdds::TopicDataType> probe(t.make());
  t.type_name = probe->getName();
  return t;
}

// A topic published per agent, in partitions or on topics named by the message's agent_id.
template <class M>
TopicType partitioned_entry(std::string (*partition)(uint32_t), const char* pattern) {
  TopicType t = entry<M>();
  t.partitioned = true;
  t.partition_pattern = pattern;
  t.partition = partition;
  t.agent_of = [](const uint8_t* data, size_t size, uint32_t& agent) {
    M m;
    if (!decode(data, size, m)) return false;
    agent = m.agent_id;
    return true;
  };
  return t;
}

// A payload that borrows `data` for deserialization (released before the payload dies).
struct BorrowedPayload {
  eprosima::fastrtps::rtps::SerializedPayload_t p;
  BorrowedPayload(const uint8_t* data, size_t size) {
    p.data = const_cast<eprosima::fastrtps::rtps::octet*>(data);
    p.length = static_cast<uint32_t>(size);
    p.max_size = static_cast<uint32_t>(size);
    p.encapsulation = size >= 2 && data[1] == 0 ? CDR_BE : CDR_LE;
  }
  ~BorrowedPayload() { p.data = nullptr; }
};

bool deserialize(fdds::TopicDataType& codec, const uint8_t* data, size_t size, void* sample) {
  if (size < 4 || size > UINT32_MAX) return false;
  BorrowedPayload bp(data, size);
  try {
    return codec.deserialize(&bp.p, sample);
  } catch (const std::exception&) {
    return false;  // e.g. a corrupt sequence length asking for too much memory
  }
}
}  // namespace

const std::vector<TopicType>& topic_types() {
  static const std::vector<TopicType> table = {
      partitioned_entry<Perception>(&firl::dds::perception_partition, "firl/agent/<id>"),
      partitioned_entry<Export>(&firl::dds::export_partition, "firl/export/<id>"),  entry<Decision>(), entry<GraphStep>(),
      entry<WeightsMsg>(),     entry<Control>(), entry<Status>(),
  };
  return table;
}

const TopicType* find_topic_type(const std::string& topic) {
  for (const auto& t : topic_types())
    if (t.topic == topic) return &t;
  return nullptr;
}

// ---- RawReader ----

RawReader::RawReader(firl::dds::Participant& p, const TopicType& type, const std::string& partition, Callback cb,
                     const std::string& topic_name)
    : participant_(p), own_(p.get()->guid().guidPrefix), codec_(type.make()), callback_(std::move(cb)) {
  fdds::Topic* topic = p.topic(topic_name.empty() ? type.topic : topic_name, type.make());
  subscriber_ = p.subscriber();
  if (!partition.empty()) subscriber_ = own_subscriber_ = p.create_partition_subscriber(partition, type.topic);
  fdds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(type.topic, qos) != ReturnCode_t::RETCODE_OK)
    throw firl::dds::DdsError("no data_reader profile '" + type.topic + "' in the DDS profiles");
  // Over the transports, not data-sharing: a data-sharing reader loses what it had not taken
  // before the writer's pool came round again (idl/profiles), and a recorder must not.
  qos.data_sharing().off();
  reader_ = firl::dds::create_reader_with_shared_id(subscriber_, topic, qos, this,
                                                    topic_name.empty() ? type.topic : topic_name);
  if (reader_ == nullptr) throw firl::dds::DdsError("cannot create DDS reader for topic " + type.topic);
}

RawReader::~RawReader() {
  if (reader_ != nullptr) {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
  }
  if (own_subscriber_ != nullptr) participant_.get()->delete_subscriber(own_subscriber_);
}

void RawReader::on_data_available(fdds::DataReader* reader) {
  void* sample = codec_->createData();
  fdds::SampleInfo info;
  while (reader->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || info.sample_identity.writer_guid().guidPrefix == own_) continue;
    // Serialize again into CDR: a fresh payload (zero-filled, so padding bytes are zero).
    eprosima::fastrtps::rtps::SerializedPayload_t payload(codec_->getSerializedSizeProvider(sample)());
    if (!codec_->serialize(sample, &payload)) {
      ++rejected_;
      continue;
    }
    ++received_;
    const int64_t ts = info.source_timestamp.to_ns();
    callback_(payload.data, payload.length, ts > 0 ? static_cast<uint64_t>(ts) : 0);
  }
  codec_->deleteData(sample);
}

void RawReader::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) {
  matched_.store(s.current_count);
}

void RawReader::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) {
  lost_ += static_cast<uint64_t>(s.total_count_change);
}

void RawReader::on_sample_rejected(fdds::DataReader*, const eprosima::fastrtps::SampleRejectedStatus& s) {
  rejected_ += static_cast<uint64_t>(s.total_count_change);
}

// ---- RawWriter ----

RawWriter::RawWriter(firl::dds::Participant& p, const TopicType& type, const std::string& partition,
                     const std::string& topic_name)
    : participant_(p), codec_(type.make()) {
  sample_ = codec_->createData();
  fdds::Topic* topic = p.topic(topic_name.empty() ? type.topic : topic_name, type.make());
  publisher_ = p.publisher();
  if (!partition.empty()) publisher_ = own_publisher_ = p.create_partition_publisher(partition, type.topic);
  fdds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(type.topic, qos) != ReturnCode_t::RETCODE_OK)
    throw firl::dds::DdsError("no data_writer profile '" + type.topic + "' in the DDS profiles");
  // A replay writes all agents' decisions through one writer, in bursts: over the transports, so
  // that a burst longer than a data-sharing pool reaches every reader whole.
  qos.data_sharing().off();
  writer_ = publisher_->create_datawriter(topic, qos, this, fdds::StatusMask::publication_matched());
  if (writer_ == nullptr) throw firl::dds::DdsError("cannot create DDS writer for topic " + type.topic);
}

RawWriter::~RawWriter() {
  firl::dds::FilterGate::OwnCalls own;  // deletes its filters: nothing writes with them now
  if (writer_ != nullptr) publisher_->delete_datawriter(writer_);
  if (own_publisher_ != nullptr) participant_.get()->delete_publisher(own_publisher_);
  codec_->deleteData(sample_);
}

bool RawWriter::write(const uint8_t* data, size_t size) {
  if (!deserialize(*codec_, data, size, sample_)) return false;
  firl::dds::FilterGate::Writing gate;
  return writer_->write(sample_);
}

void RawWriter::on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus&) {
  firl::dds::FilterGate::change_made();
}

int RawWriter::matched() const {
  fdds::PublicationMatchedStatus s;
  writer_->get_publication_matched_status(s);
  return s.current_count;
}

bool RawWriter::wait_acked(double seconds) {
  return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(seconds)) == ReturnCode_t::RETCODE_OK;
}

// ---- decode ----

template <class M>
bool decode(const uint8_t* data, size_t size, M& out) {
  using Traits = firl::dds::TopicTraits<M>;
  typename Traits::PubSub codec;
  typename Traits::Wire wire;
  if (!deserialize(codec, data, size, &wire)) return false;
  firl::dds::from_wire(wire, out);
  return true;
}

template bool decode<Perception>(const uint8_t*, size_t, Perception&);
template bool decode<Export>(const uint8_t*, size_t, Export&);
template bool decode<Decision>(const uint8_t*, size_t, Decision&);
template bool decode<GraphStep>(const uint8_t*, size_t, GraphStep&);
template bool decode<WeightsMsg>(const uint8_t*, size_t, WeightsMsg&);
template bool decode<Control>(const uint8_t*, size_t, Control&);
template bool decode<Status>(const uint8_t*, size_t, Status&);

}  // namespace firl::recorder
