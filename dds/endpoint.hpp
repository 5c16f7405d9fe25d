// Typed writers and readers of plain messages. QoS comes from the writer/reader profile named
// after the topic in the XML profiles. Readers queue what arrives (taken from the DDS listener
// thread) and notify an optional Signal; the owner drains the queue from its own thread.
#pragma once

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <set>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "dds/participant.hpp"
#include "dds/reader_entity.hpp"
#include "dds/recipient_filter.hpp"
#include "dds/topics.hpp"

namespace firl::dds {

namespace detail {
inline std::string qos_error(const char* what, const std::string& topic) {
  return std::string("cannot create DDS ") + what + " for topic " + topic;
}
}  // namespace detail

// How samples reach endpoints of other processes on the same host. kAuto: Fast DDS's data-sharing
// where the type and QoS allow (a write notifies each reader, each data-sharing reader has a
// listener thread of its own); kTransport: always the transports (UDP or shared-memory ports,
// one receive thread per port for all readers of the participant). A reader per neighbour (dds.scope_by
// topic) runs faster over the transports: 25 agents 172 against 138 rounds/s, 100 agents 24.6
// against 15.2 (bench/HISTORY.md, session 17). Since rounds run on the receive thread (session
// 22), so does one reader of many writers (partitions): 25 agents 308.7-337.2 against 251.4-263.9;
// and one receive thread then takes exports in order with perceptions (agent_node.cpp,
// make_export_writer).
enum class Delivery { kAuto, kTransport };

// Counts of what happened on an endpoint, for logs and tests.
struct EndpointCounters {
  std::atomic<uint64_t> messages{0};
  std::atomic<uint64_t> lost{0};       // reader: samples lost (DDS sample-lost status)
  std::atomic<uint64_t> rejected{0};   // reader: samples rejected by DDS resource limits
  std::atomic<int> matched{0};         // current matched remote endpoints
};

// Counts every match, unmatch and new endpoint of this process: what a caller derived from
// matched_participants() stays true while it has not moved.
inline std::atomic<uint64_t>& match_generation() {
  static std::atomic<uint64_t> g{0};
  return g;
}

// Signals woken by every match and unmatch of this process's endpoints, writers' included (a
// reader's own signal hears only of its own). The owner removes its signal before it goes.
class MatchWatchers {
 public:
  static MatchWatchers& process() {
    // Never destroyed: Fast DDS's threads may report a match during the process's exit, after
    // function-local statics made later than its singletons are gone.
    static MatchWatchers* w = new MatchWatchers;
    return *w;
  }
  void add(Signal* s) {
    std::lock_guard<std::mutex> lk(mu_);
    signals_.insert(s);
  }
  void remove(Signal* s) {
    std::lock_guard<std::mutex> lk(mu_);
    signals_.erase(s);
  }
  void notify() {
    std::lock_guard<std::mutex> lk(mu_);
    for (Signal* s : signals_) s->notify();
  }

 private:
  std::mutex mu_;
  std::set<Signal*> signals_;
};

// The remote participants (GUID prefixes, guid_prefix_text) of an endpoint's current matches,
// from its matched-status callbacks: who it is matched with, not just how many (a killed peer
// stays matched until its lease ends, and its replacement is another participant).
class MatchedParticipants {
 public:
  MatchedParticipants() { ++match_generation(); }
  // A match (change > 0) or unmatch (change < 0) of the remote endpoint `handle`. Fast DDS 2.9
  // calls the listener once per match or unmatch, with that endpoint's handle (since 2.6 on
  // unmatch too), so `change` is +1 or -1.
  void on_match(const eprosima::fastrtps::rtps::InstanceHandle_t& handle, int32_t change) {
    if (change == 0) return;
    const eprosima::fastrtps::rtps::GUID_t guid = eprosima::fastrtps::rtps::iHandle2GUID(handle);
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (change > 0) endpoints_.insert(guid);
      else endpoints_.erase(guid);
    }
    ++match_generation();
    MatchWatchers::process().notify();
  }
  std::vector<std::string> get() const {
    std::set<std::string> prefixes;
    {
      std::lock_guard<std::mutex> lk(mu_);
      for (const auto& g : endpoints_) prefixes.insert(guid_prefix_text(g.guidPrefix.value));
    }
    return {prefixes.begin(), prefixes.end()};  // sorted
  }

 private:
  mutable std::mutex mu_;
  std::set<eprosima::fastrtps::rtps::GUID_t> endpoints_;  // the remote endpoints matched now
};

// A write this long (seconds) waited on something: a data-sharing reader's lock (Fast DDS 2.9
// waits 1 s for it, then throws), a full history, a flow controller.
inline constexpr double kSlowWriteS = 0.1;
// Failed and slow writes of every Writer of this process, those since deleted included (for the
// agent's exit line and the coordinator's last: an agent's writers are made again now and then).
struct ProcessWrites {
  std::atomic<uint64_t> failed{0};
  std::atomic<uint64_t> slow{0};
};
inline ProcessWrites& process_writes() {
  static ProcessWrites w;
  return w;
}

template <class M>
class Writer : public eprosima::fastdds::dds::DataWriterListener {
 public:
  using Traits = TopicTraits<M>;

  // `partition` (optional): the writer gets a publisher of its own in that DDS partition, so
  // only readers in the same partition match (e.g. one agent's perceptions). `topic_name`
  // (optional): another topic with the type and QoS of Traits::kName (agent_topic()).
  explicit Writer(Participant& p, const std::string& partition = "", const std::string& topic_name = "",
                  Delivery delivery = Delivery::kAuto)
      : participant_(p) {
    namespace fdds = eprosima::fastdds::dds;
    fdds::Topic* topic = p.topic(topic_name.empty() ? Traits::kName : topic_name, new typename Traits::PubSub());
    publisher_ = p.publisher();
    if (!partition.empty()) publisher_ = own_publisher_ = p.create_partition_publisher(partition, Traits::kName);
    fdds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(Traits::kName, qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("no data_writer profile '") + Traits::kName + "' in the DDS profiles");
    if (p.secure() || delivery == Delivery::kTransport) qos.data_sharing().off();
    if constexpr (kFiltered) qos.writer_resource_limits().reader_filters_allocation.maximum = kMaxWriterFilters;
    writer_ = publisher_->create_datawriter(topic, qos, this, fdds::StatusMask::publication_matched());
    if (writer_ == nullptr) throw DdsError(detail::qos_error("writer", Traits::kName));
  }
  ~Writer() override {
    FilterGate::OwnCalls own;  // deletes the writer's filters: nothing writes with them now
    if (writer_ != nullptr) publisher_->delete_datawriter(writer_);
    if (own_publisher_ != nullptr) participant_.get()->delete_publisher(own_publisher_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Publishes one message. Returns false if DDS refused it (e.g. history full past the blocking
  // time) or threw, and counts it in process_writes().failed: Fast DDS 2.9's data-sharing notify throws
  // (boost: "Interprocess mutex timeout when locking") when a reader's process died holding its
  // shared-memory lock, and also when it merely held it past the timeout on a machine loaded by
  // hundreds of processes (N = 200 on 2 cores: an agent's status write ended the agent, session
  // 19). The message is lost, as a best-effort one may be; the caller goes on.
  bool write(const M& m) {
    typename Traits::Wire wire;
    to_wire(m, wire);
    bool ok = false;
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::optional<FilterGate::Writing> gate;
      if constexpr (kFiltered) gate.emplace();
      try {
        ok = writer_->write(&wire);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(kSlowWriteS)) ++process_writes().slow;
    if (ok) ++counters_.messages;
    else ++process_writes().failed;
    return ok;
  }
  int matched() const { return counters_.matched.load(); }
  const EndpointCounters& counters() const { return counters_; }
  // Blocks until every reliable reader acknowledged what was written, or the timeout passes.
  bool wait_acked(double seconds) {
    eprosima::fastrtps::Duration_t d(seconds);
    return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  // The participants of the readers it is matched with, sorted.
  std::vector<std::string> matched_participants() const { return matched_with_.get(); }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
    counters_.matched.store(s.current_count);  // before on_match's notifications: a woken thread reads it
    matched_with_.on_match(s.last_subscription_handle, s.current_count_change);
    FilterGate::change_made();  // a change of this thread's to a writer's filters is made
  }

 private:
  // Readers of exports may filter them by recipient: writes keep off the filters while they change.
  static constexpr bool kFiltered = std::is_same_v<M, Export>;
  Participant& participant_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Publisher* own_publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  EndpointCounters counters_;
  MatchedParticipants matched_with_;
};

template <class M>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Traits = TopicTraits<M>;
  // Called from the DDS thread for each message, instead of queueing it, when given.
  using Callback = std::function<void(M&&)>;

  // `partition` (optional): the reader gets a subscriber of its own in that DDS partition.
  // (Partitions, not SQL content filters, scope per-agent traffic: Fast DDS 2.9's SQL filters need
  // TypeObjects, cost the writer a core at 25 agents, and TypeObjects crash fast-discovery-server.)
  // `topic_name` (optional): as for the Writer. `recipient` (optional, exports only): the reader
  // is agent `recipient`'s, and takes only the exports that name it or no one; writers filter
  // for it before they send where Fast DDS can (recipient_filter.hpp says where).
  // `on_data` (optional): called on the DDS thread after each batch of messages was queued (or
  // handed to `callback`), instead of notifying `signal`, which then hears of matches only.
  Reader(Participant& p, Signal* signal = nullptr, Callback callback = nullptr, size_t max_queue = 100000,
         const std::string& partition = "", const std::string& topic_name = "", Delivery delivery = Delivery::kAuto,
         std::optional<uint32_t> recipient = std::nullopt, std::function<void()> on_data = nullptr)
      : participant_(p),
        signal_(signal),
        callback_(std::move(callback)),
        on_data_(std::move(on_data)),
        max_queue_(max_queue) {
    namespace fdds = eprosima::fastdds::dds;
    const std::string name = topic_name.empty() ? Traits::kName : topic_name;
    fdds::Topic* topic = p.topic(name, new typename Traits::PubSub());
    subscriber_ = p.subscriber();
    if (!partition.empty()) subscriber_ = own_subscriber_ = p.create_partition_subscriber(partition, Traits::kName);
    try {
      fdds::DataReaderQos qos;
      if (subscriber_->get_datareader_qos_from_profile(Traits::kName, qos) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        throw DdsError(std::string("no data_reader profile '") + Traits::kName + "' in the DDS profiles");
      if (p.secure() || delivery == Delivery::kTransport) qos.data_sharing().off();
      fdds::TopicDescription* description = topic;
      if (recipient) {
        // A name of its own per reader: a reader made again may be made before the old one goes.
        static std::atomic<uint64_t> made{0};
        FilterGate::OwnCalls own;
        const std::string expression = recipient_filter_expression(*recipient);
        filtered_ = p.get()->create_contentfilteredtopic(name + "/for/" + expression + "/" + std::to_string(made++),
                                                         topic, expression, {}, kRecipientFilterClass);
        if (filtered_ == nullptr)
          throw DdsError("cannot create the recipient filter of agent " + expression + " on topic " + name);
        description = filtered_;
      }
      reader_ = create_reader_with_shared_id(subscriber_, description, qos, this, name);
      if (reader_ == nullptr) throw DdsError(detail::qos_error("reader", Traits::kName));
    } catch (...) {  // nothing of it stays in the participant
      FilterGate::OwnCalls own;
      if (filtered_ != nullptr) p.get()->delete_contentfilteredtopic(filtered_);
      if (own_subscriber_ != nullptr) p.get()->delete_subscriber(own_subscriber_);
      throw;
    }
  }
  ~Reader() override {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
    if (filtered_ != nullptr) {
      FilterGate::OwnCalls own;
      participant_.get()->delete_contentfilteredtopic(filtered_);
    }
    if (own_subscriber_ != nullptr) participant_.get()->delete_subscriber(own_subscriber_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Moves the reader to other partitions (it must have been created in one of its own). DDS
  // re-matches: writers no longer in scope stop sending, new ones match; a reliable
  // transient-local writer then resends its newest samples, so nothing written just before the
  // match is missed. An empty list subscribes to nothing (partition `none`).
  void set_partitions(const std::vector<std::string>& partitions, const std::string& none) {
    if (own_subscriber_ == nullptr)
      throw DdsError(std::string("reader of ") + Traits::kName + " has no partition of its own to change");
    eprosima::fastdds::dds::SubscriberQos q = own_subscriber_->get_qos();
    q.partition().clear();
    for (const auto& s : partitions) q.partition().push_back(s.c_str());
    if (partitions.empty()) q.partition().push_back(none.c_str());
    if (own_subscriber_->set_qos(q) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot change the partitions of the reader of ") + Traits::kName);
  }

  // Moves everything queued so far into `out` (appending). Returns how many.
  size_t take(std::vector<M>& out) {
    std::lock_guard<std::mutex> lk(mu_);
    size_t n = queue_.size();
    for (auto& m : queue_) out.push_back(std::move(m));
    queue_.clear();
    return n;
  }
  size_t pending() {
    std::lock_guard<std::mutex> lk(mu_);
    return queue_.size();
  }
  int matched() const { return counters_.matched.load(); }
  const EndpointCounters& counters() const { return counters_; }
  // Its RTPS GUID (the entity id: dds/reader_entity.hpp).
  eprosima::fastrtps::rtps::GUID_t guid() const { return reader_->guid(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    typename Traits::Wire wire;
    eprosima::fastdds::dds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&wire, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      M m;
      from_wire(wire, m);
      ++counters_.messages;
      any = true;
      if (callback_) {
        callback_(std::move(m));
      } else {
        std::lock_guard<std::mutex> lk(mu_);
        if (queue_.size() >= max_queue_) {
          queue_.pop_front();
          ++counters_.lost;
        }
        queue_.push_back(std::move(m));
      }
    }
    if (!any) return;
    if (on_data_)
      on_data_();
    else if (signal_ != nullptr)
      signal_->notify();
  }
  // The participants of the writers it is matched with, sorted.
  std::vector<std::string> matched_participants() const { return matched_with_.get(); }

  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
    counters_.matched.store(s.current_count);  // before on_match's notifications: a woken thread reads it
    matched_with_.on_match(s.last_publication_handle, s.current_count_change);
    if (signal_ != nullptr) signal_->notify();
  }
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& s) override {
    counters_.lost.store(counters_.lost.load() + static_cast<uint64_t>(s.total_count_change));
  }
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastrtps::SampleRejectedStatus& s) override {
    counters_.rejected.store(counters_.rejected.load() + static_cast<uint64_t>(s.total_count_change));
  }

 private:
  Participant& participant_;
  Signal* signal_;
  Callback callback_;
  std::function<void()> on_data_;
  size_t max_queue_;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Subscriber* own_subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  eprosima::fastdds::dds::ContentFilteredTopic* filtered_ = nullptr;
  std::mutex mu_;
  std::deque<M> queue_;
  EndpointCounters counters_;
  MatchedParticipants matched_with_;
};

// Every agent's messages of a per-agent topic (perceptions, exports), for the coordinator's
// traces and the viewer: one reader in `all_partitions` (a wildcard), or with `per_agent_topics`
// (dds.scope_by topic) one reader on each agent's topic of a swarm of `num_agents`.
template <class M>
class AllAgentsReader {
 public:
  using Callback = typename Reader<M>::Callback;
  AllAgentsReader(Participant& p, bool per_agent_topics, uint32_t num_agents, const std::string& all_partitions,
                  Callback callback = nullptr, size_t max_queue = 100000) {
    if (!per_agent_topics) {
      readers_.push_back(std::make_unique<Reader<M>>(p, nullptr, callback, max_queue, all_partitions));
      return;
    }
    for (uint32_t id = 0; id < num_agents; ++id)
      readers_.push_back(std::make_unique<Reader<M>>(p, nullptr, callback, max_queue, "", agent_topic<M>(id)));
  }
  size_t take(std::vector<M>& out) {
    size_t n = 0;
    for (auto& r : readers_) n += r->take(out);
    return n;
  }

 private:
  std::vector<std::unique_ptr<Reader<M>>> readers_;
};

}  // namespace firl::dds
