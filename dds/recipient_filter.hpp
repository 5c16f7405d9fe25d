// Exports sent only to the agents they are for: a Fast DDS content filter of firl's own class.
//
// An agent listens to the exports of every agent its radio reaches plus a margin (the scope:
// Perception.nearby), so that a neighbour's reader has matched before that neighbour comes into
// range. Only some of them use the export of a round: this round's neighbours, and the next
// round's, whose Γ runs on it (Perception.audience: within comm range + one round of two agents
// closing at top speed). So each export names its recipients (Export.recipients), and an agent's
// export readers subscribe through a content-filtered topic of class kRecipientFilterClass whose
// expression is the agent's id. Fast DDS 2.9 hands the filter to the writer with the reader's
// discovery data, and a writer whose participant has the factory registered (every firl
// participant) evaluates it per reader before it sends: a reader in the margin stays matched
// and is sent nothing. Fast DDS filters on the writer's side only for a reader it sends to over
// the transports (not by data-sharing, not in its own process, not by multicast), and for at
// most reader_filters_allocation.maximum readers (firl's export writers: kMaxWriterFilters);
// the other readers filter what they are handed. Readers without the filter (the recorder, the
// coordinator's traces, the viewer) hear every export.
//
// Not Fast DDS's SQL filters (dropped in an early session): they need TypeObjects, which crash
// fast-discovery-server, and they cost the writer a core at 25 agents. This one reads the
// recipients straight out of the serialized payload.
#pragma once

#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace firl::dds {

inline constexpr const char* kRecipientFilterClass = "FIRL_RECIPIENT";
// The readers an export writer filters for (Fast DDS's default is 32; an agent's scope holds ~15).
inline constexpr uint32_t kMaxWriterFilters = 256;

// The filter expression of agent `id`'s readers: its id in decimal.
std::string recipient_filter_expression(uint32_t id);

// Whether a serialized msg::Export (CDR with its 4-byte encapsulation header, either endianness)
// is for agent `id`: true when its recipients name it or are empty (for everyone), and when the
// bytes do not parse as an Export (the reader's own deserialisation then decides, and says so).
bool export_is_for(const uint8_t* data, size_t length, uint32_t id);

// Makes the filters of kRecipientFilterClass. The type must be firl::msg::Export and the
// expression a decimal agent id (else RETCODE_BAD_PARAMETER: the reader is not made). Stateless;
// one instance serves every participant of the process.
class RecipientFilterFactory : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const eprosima::fastdds::dds::TopicDataType* data_type,
                                     const char* filter_expression, const ParameterSeq& filter_parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter_instance) override;
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     eprosima::fastdds::dds::IContentFilter* filter_instance) override;
  // Filters made and not yet deleted, in every participant of the process: one per reader that
  // filters, and one in each writer matched with such a reader that filters for it.
  static size_t live_filters();
};

RecipientFilterFactory& recipient_filter_factory();

// Keeps a write off a writer's filters while Fast DDS changes them.
//
// Fast DDS 2.9 keeps a writer's filters in a map that its discovery thread changes (a reader
// matched or unmatched: the factory makes or deletes that reader's filter, then the map gains or
// loses its entry) without the writer's lock, under which write() walks the same map: a race
// (fixed upstream only for removals, in 3.0). Both sides pass through firl's code, in order:
// the factory's call, the map's change, then the writer's matched-status callback, all in one
// DDS thread. So the factory (for a writer) marks a change of its thread pending, which holds
// new writes back, and waits for the writes under way to end; the next matched callback in that
// thread clears it. A write waits while any change is pending. Each wait gives up after kWaitMs,
// so an order other than that one costs a wait, never a deadlock (counted in expired()): a
// reader whose QoS changed without a match (Fast DDS calls no matched callback then), or a
// writer deleted between the two.
class FilterGate {
 public:
  static constexpr int kWaitMs = 50;

  // Around DataWriter::write of an export (Writing does both).
  static void begin_write();
  static void end_write();
  class Writing {
   public:
    Writing() { begin_write(); }
    ~Writing() { end_write(); }
    Writing(const Writing&) = delete;
    Writing& operator=(const Writing&) = delete;
  };
  // The factory is about to make or delete a writer's filter: the map changes next.
  static void change_coming();
  // A writer's matched-status callback: this thread's change, if any, is made.
  static void change_made();
  // Waits that gave up (a pending change with no callback after it, or a write that would not end).
  static uint64_t expired();

  // Marks this thread's calls into Fast DDS as firl's own (a reader's filtered topic made or
  // deleted, a writer or participant deleted): the factory's calls then change no writer's map
  // that a write could be walking, and are not gated.
  class OwnCalls {
   public:
    OwnCalls();
    ~OwnCalls();
    OwnCalls(const OwnCalls&) = delete;
    OwnCalls& operator=(const OwnCalls&) = delete;
   private:
    bool was_;
  };
  static bool own_call();
};

}  // namespace firl::dds
