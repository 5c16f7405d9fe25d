// The topics of firl and how each plain message maps to its generated DDS type.
// TopicTraits<M> names the topic (also the name of its writer/reader QoS profile), the wire type,
// and the conversions. Conversions from the wire validate nothing beyond the wire format; the
// receiving component checks contents (sizes, NaN, ids, rounds) and counts rejections.
#pragma once

#include <firl/firl.h>  // generated into <build>/generated (see idl/CMakeLists.txt)
#include <firl/firlPubSubTypes.h>

#include <stdexcept>
#include <string>

#include "protocol/messages.hpp"

namespace firl::dds {

template <class M>
struct TopicTraits;

#define FIRL_TOPIC(Plain, WireT, topic_name)                                             \
  template <>                                                                            \
  struct TopicTraits<Plain> {                                                            \
    using Wire = msg::WireT;                                                             \
    using PubSub = msg::WireT##PubSubType;                                               \
    static constexpr const char* kName = topic_name;                                     \
  };                                                                                     \
  void to_wire(const Plain& in, msg::WireT& out);                                        \
  void from_wire(const msg::WireT& in, Plain& out);

FIRL_TOPIC(Perception, Perception, "firl/perception")
FIRL_TOPIC(Export, Export, "firl/export")
FIRL_TOPIC(Decision, Decision, "firl/decision")
FIRL_TOPIC(GraphStep, GraphStep, "firl/graph_step")
FIRL_TOPIC(WeightsMsg, Weights, "firl/weights")
FIRL_TOPIC(Control, Control, "firl/control")
FIRL_TOPIC(Status, Status, "firl/status")
#undef FIRL_TOPIC

// The bounds of the perceptions' and exports' sequences in idl/firl.idl (bounded, so that Fast DDS
// can deliver them by data-sharing between processes of one host). to_wire throws WireBoundError
// naming the field when a message holds more.
inline constexpr size_t kMaxNeighbours = 1024;  // Perception.neighbours, .nearby and .audience
inline constexpr size_t kMaxFeatures = 64;      // Export.features, Decision.features
inline constexpr size_t kMaxQValues = 1024;     // Decision.q_values: one per action
inline constexpr size_t kMaxRecipients = 128;   // Export.recipients (an agent with more neighbours names none: for all)

struct WireBoundError : std::length_error {
  using std::length_error::length_error;
};

// The DDS partition of agent `id`'s perceptions (one writer per agent on the coordinator's side,
// so each agent receives its own perception only).
inline std::string perception_partition(uint32_t id) { return "firl/agent/" + std::to_string(id); }

// The DDS partition of agent `id`'s exports (its writer's only partition). Readers subscribe to
// the partitions of the agents their radio reaches, or to all of them with kAllExports.
inline std::string export_partition(uint32_t id) { return "firl/export/" + std::to_string(id); }
inline const char* const kAllExports = "firl/export/*";
inline const char* const kNoExports = "firl/export/-";  // matches no agent's writer

// dds.scope_by topic: agent `id`'s perceptions and exports on a topic of their own
// ("firl/perception/3", "firl/export/3") instead of a partition of the shared topic. A Fast DDS
// discovery server relays a client's endpoints only to the clients with an endpoint on the same
// topic (partitions do not count), so each agent then discovers the coordinator and the agents
// its radio reaches, not the whole swarm.
inline std::string agent_topic(const std::string& topic, uint32_t id) { return topic + "/" + std::to_string(id); }
template <class M>
std::string agent_topic(uint32_t id) {
  return agent_topic(TopicTraits<M>::kName, id);
}

// All topic names, for tools that subscribe to everything (record, view).
inline const char* const kAllTopics[] = {"firl/perception", "firl/export", "firl/decision", "firl/graph_step",
                                         "firl/weights",    "firl/control", "firl/status"};

}  // namespace firl::dds
