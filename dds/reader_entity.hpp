#pragma once
// One RTPS entity id for every reader of an agent's export topic (dds.scope_by topic).
//
// A writer matched with several readers sends each sample as one DATA submessage naming a reader
// entity id: the readers' common one, or ENTITYID_UNKNOWN when their ids differ (Fast DDS 2.9,
// RTPSMessageGroup). Fast DDS numbers a participant's endpoints in creation order, so the ~10
// neighbour readers of an agent's exports, in as many participants, never share one, and each
// participant that receives such a sample offers it to every reader it has (MessageReceiver::
// findAllReaders): ~20 readers locked and asked whether they know the writer, for each export.
// Under callgrind's cache simulation (one agent of 25, a 400 m radio) that walk was a quarter of
// the agent's misses (bench/HISTORY.md, session 26). Readers of firl/export/<id> take the entity
// id kSharedReaderBase + id instead, the same in every participant, and a sample reaches its one
// reader by a hash look-up.
//
// Fast DDS's own ids count up from 1 per participant (24 bits), those given here are 16-bit
// (RTPSEndpointQos::entity_id): after 16 384 endpoints made in one participant, a reader of Fast
// DDS's numbering could meet one of these (writers cannot: their ids are of another kind). Both
// directions are covered in create_reader_with_shared_id: a reader that cannot take its shared id
// (taken: a reader made again before the old one goes, or such a meeting) takes one of Fast DDS's,
// and one of Fast DDS's numbering that meets a taken id is made again with the next. A reader
// outside firl's (another tool's) with an id of its own only makes the writer name no reader again.
#include <cstdint>
#include <optional>
#include <string>

namespace eprosima::fastdds::dds {
class DataReader;
class DataReaderListener;
class DataReaderQos;
class Subscriber;
class TopicDescription;
}  // namespace eprosima::fastdds::dds

namespace firl::dds {

inline constexpr int kSharedReaderBase = 16384;
inline constexpr uint32_t kSharedReaderIds = 16384;  // agents 0..16383; RTPSEndpointQos::entity_id is int16_t

// The entity id all of firl's readers of `topic` take: kSharedReaderBase + id for
// "firl/export/<id>" with a decimal id below kSharedReaderIds, else none (Fast DDS numbers them).
std::optional<int16_t> shared_reader_entity_id(const std::string& topic);

// False when FIRL_SHARED_READER_IDS=0 (read once): every reader then takes Fast DDS's numbering,
// as before session 26 (for A/B measurements, or beside a DDS tool that wants those ids itself).
bool shared_reader_ids_on();

// create_datareader with the shared entity id of `topic_name` when it has one (and
// shared_reader_ids_on()), falling back to
// Fast DDS's numbering when that id is taken in the participant; tries Fast DDS's numbering up
// to three times (an id of its own can meet a taken shared one). nullptr when every try failed.
eprosima::fastdds::dds::DataReader* create_reader_with_shared_id(eprosima::fastdds::dds::Subscriber* subscriber,
                                                                 eprosima::fastdds::dds::TopicDescription* topic,
                                                                 eprosima::fastdds::dds::DataReaderQos qos,
                                                                 eprosima::fastdds::dds::DataReaderListener* listener,
                                                                 const std::string& topic_name);

}  // namespace firl::dds
