// firl's DDS layer: one participant per process, typed writers and readers of the plain message
// structs (protocol/messages.hpp), QoS and transports from the XML profiles in idl/profiles/.
// Every create is checked (a failure throws DdsError naming the entity and topic); teardown
// deletes contained entities first.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "config/config.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace firl::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The domain id to use: FIRL_DOMAIN from the environment if set (0..232), else the config's.
// Throws DdsError on a malformed FIRL_DOMAIN.
uint32_t effective_domain(const config::DdsConfig& cfg);

// How many participants one host can run in `domain`. Fast DDS gives each participant of a host
// its own participant id and listens on 7400 + 250 x domain + 11 + 2 x id (the RTPS port mapping);
// one whose port would pass 65535 is still made, but discovers no one and no one discovers it.
// 29 063 in domain 0, 438 in 229, 188 in 231, 63 in 232 (a discovery server's own port, given in
// dds.server, takes no id). A domain's range is 250 ports: from participant id 120 on, its ports
// are the next domain's, so two large swarms at once want domains further apart.
uint32_t participants_per_host(uint32_t domain);

// The largest domain in which one host can run `participants`, or -1 if none can.
int largest_domain_for(uint32_t participants);

// The XML profiles file: cfg.profiles_file, else $FIRL_PROFILES, else the installed copy, else the
// source tree's idl/profiles/firl_profiles.xml. Throws DdsError if none exists.
std::string profiles_path(const config::DdsConfig& cfg);

// A wake-up shared by several readers: the main loop waits on it, readers notify it on data,
// stop() wakes everyone for shutdown. One thread waits at a time.
// Signal(Signal::kMovableDeadline) also has a deadline that any thread can move while the waiter
// sleeps (arm(), then wait()): an eventfd and a timerfd the waiter polls. Moving the deadline is one
// system call and wakes no one, where a condition variable's waiter would have to be woken to wait
// again. notify() then makes a system call only while the waiter sleeps.
class Signal {
 public:
  enum Mode { kCondition, kMovableDeadline };
  explicit Signal(Mode mode = kCondition);
  ~Signal();
  Signal(const Signal&) = delete;
  Signal& operator=(const Signal&) = delete;

  void notify();
  // Waits until notified since the last wait, stopped, or the deadline passes. Returns false on
  // timeout. (kMovableDeadline: arms the deadline first.)
  bool wait_until(std::chrono::steady_clock::time_point deadline);
  bool wait_for(std::chrono::duration<double> d) {
    return wait_until(std::chrono::steady_clock::now() +
                      std::chrono::duration_cast<std::chrono::steady_clock::duration>(d));
  }
  // kMovableDeadline only: sets the deadline of the wait in progress or the next one (max: none).
  // Returns false if the timer could not be set (it cannot, short of a broken fd).
  bool arm(std::chrono::steady_clock::time_point deadline);
  // kMovableDeadline only: waits until notified since the last wait, stopped, or the armed
  // deadline passes (arm before each wait: a deadline that passed and was waited out is gone).
  // Returns false on timeout. Throws DdsError if the fds cannot be polled.
  bool wait();
  void stop();
  bool stopped() const { return stopped_.load(); }

 private:
  const Mode mode_;
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t seq_ = 0;  // kCondition: under mu_
  uint64_t seen_ = 0;
  std::atomic<bool> stopped_{false};
  // kMovableDeadline: notify() counts in fd_seq_ and writes event_fd_ only while sleeping_.
  std::atomic<uint64_t> fd_seq_{0};
  std::atomic<bool> sleeping_{false};
  int event_fd_ = -1, timer_fd_ = -1;
};

// A GUID prefix (12 bytes: one participant) as Fast DDS prints it, "01.0f.78.fd.03.72.94.e2.00.00.00.00".
std::string guid_prefix_text(const unsigned char* prefix);

class Participant {
 public:
  // Joins the domain with the configured profile. `name` shows in discovery tools. With
  // cfg.security.enabled, the participant authenticates as the identity security_identity()
  // picks (`identity` is the role's default: "coordinator", "agent-3", ...) and its files are
  // checked first; a missing or bad file is a DdsError naming it.
  // `shared_memory` false: with local or local-shm, UDP on 127.0.0.1 only (profile local-udp), for
  // a process that may be killed while others run on (the coordinator): Fast DDS 2.9 keeps a
  // killed process's shared-memory ports in the others' transports, and traffic to the process
  // that replaces it can then be lost for good. Throws DdsError.
  Participant(const config::DdsConfig& cfg, const std::string& name, const std::string& identity = "",
              bool shared_memory = true);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  uint32_t domain() const { return domain_; }
  const std::string& profile_name() const { return profile_name_; }
  // Whether its transports include shared memory (Fast DDS's builtin ones do), whose segment
  // files only the participant's teardown removes.
  bool uses_shared_memory() const { return shared_memory_; }
  // Its GUID prefix as dotted hex bytes (guid_prefix_text), which names it to other processes.
  std::string guid_prefix() const;
  // How the names of its data-sharing segments begin: `fast_datasharing_<GUID prefix>_`.
  std::string data_sharing_prefix() const;
  // Unlinks the data-sharing segments of this participant's writers and readers
  // (`<dir>/fast_datasharing_<its GUID prefix>_*`): for a process that leaves without the
  // teardown, which would remove them. Readers elsewhere that map them keep their mappings.
  // Returns the files removed.
  size_t remove_data_sharing_files(const std::string& dir = "/dev/shm") const;
  // Whether DDS-Security is on. Its endpoints then leave data-sharing off: a data-sharing pool is
  // a plain file in /dev/shm, which no crypto plugin protects. Fast DDS 2.9 already keeps it off
  // with security (a secure swarm with this unset mapped no segment); firl says so itself.
  bool secure() const { return secure_; }
  // The DDS-Security identity it authenticates as; empty when security is off.
  const std::string& identity() const { return identity_; }
  // "profile local", or "profile local, DDS-Security as agent-3 (CN=agent-3,O=firl)", for logs.
  std::string describe() const;
  // Remote participants discovered and not (yet) removed or dropped: for the logs of a process
  // whose endpoints do not match (is discovery at fault, or the other side's endpoints?).
  int remote_participants() const;

  // A publisher / subscriber of its own in one DDS partition (`topic` only names it in errors).
  // Throws DdsError; the caller deletes it with get()->delete_publisher / delete_subscriber.
  eprosima::fastdds::dds::Publisher* create_partition_publisher(const std::string& partition, const std::string& topic);
  eprosima::fastdds::dds::Subscriber* create_partition_subscriber(const std::string& partition,
                                                                  const std::string& topic);

  // The topic of that name, registering the type on first use; takes ownership of type_support
  // (a new object per call). Thread-safe.
  eprosima::fastdds::dds::Topic* topic(const std::string& topic_name,
                                       eprosima::fastdds::dds::TopicDataType* type_support);

 private:
  std::mutex mu_;
  uint32_t domain_ = 0;
  std::string profile_name_;
  bool shared_memory_ = false;
  bool secure_ = false;
  std::string identity_;
  std::string subject_;
  struct DiscoveryCount;
  std::unique_ptr<DiscoveryCount> discovery_;  // outlives participant_ (declared before it)
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
};

}  // namespace firl::dds
