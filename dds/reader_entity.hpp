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
// OFF BY DEFAULT since session 27 (FIRL_SHARED_READER_IDS=1 turns it on, for measurements): with
// readers that come and go through a discovery server, a writer now and then sends one of them
// nothing at all. A swarm of 16 agents whose scopes narrow at every change (dds.export_slack 0,
// test Swarm.ReadersMadeAgainThroughAServerHearTheirWriters) lost a neighbour's exports for good
// in 2 of 9 runs with shared ids, even with every reader made again under a GUID of its own, and
// in none of 8 with Fast DDS's numbering; 25 agents of the default lattice stalled in 5 of 14
// runs with a remade reader's former GUID, in none of 12 with a new one and none of 8 with Fast
// DDS's numbering. Why the writer drops the reader is not known (Fast DDS 2.9's discovery server
// and its writer-side filters are where to look). What it gained: an agent's CPU per round 7-10 %
// lower at N = 25 and 200 (session 26, when a remade reader took its shared id back; now that it
// takes Fast DDS's numbering, its writers name no reader while it lives, and the gain fades as
// scopes change).
//
// Fast DDS's own ids count up from 1 per participant (24 bits), those given here are 16-bit
// (RTPSEndpointQos::entity_id): after 16 384 endpoints made in one participant, a reader of Fast
// DDS's numbering could meet one of these (writers cannot: their ids are of another kind).
// create_reader_with_shared_id covers what it can: a reader whose shared id a reader of the same
// subscriber holds (one made again before the old one goes; firl's readers of these topics are all
// in their participant's default subscriber) takes one of Fast DDS's at once, one that Fast DDS
// refuses the shared id takes one of Fast DDS's after an error in Fast DDS's log, and one of Fast
// DDS's numbering that meets a held id is tried again with the next, three times in all.
// What it costs:
// - a reader with an id of Fast DDS's (made again while the old one lived, or another tool's)
//   makes its writer name no reader again, for all of that writer's readers, until it goes;
// - a reader deleted and made again later (a neighbour that left the scope and came back) takes
//   Fast DDS's numbering too: a shared id is taken once per participant, so no GUID comes back.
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

// True only when FIRL_SHARED_READER_IDS=1 (read once); else every reader takes Fast DDS's
// numbering, as before session 26 and since session 27 (see above).
bool shared_reader_ids_on();

// create_datareader with the shared entity id of `topic_name` when it has one (and
// shared_reader_ids_on()), falling back to Fast DDS's numbering when a reader of `subscriber`'s
// participant has taken that id before, a reader of `subscriber` holds it, or Fast DDS refuses it;
// tries Fast DDS's numbering up to three times (an id of its own can meet a held shared one).
// nullptr when every try failed.
eprosima::fastdds::dds::DataReader* create_reader_with_shared_id(eprosima::fastdds::dds::Subscriber* subscriber,
                                                                 eprosima::fastdds::dds::TopicDescription* topic,
                                                                 eprosima::fastdds::dds::DataReaderQos qos,
                                                                 eprosima::fastdds::dds::DataReaderListener* listener,
                                                                 const std::string& topic_name);

}  // namespace firl::dds
