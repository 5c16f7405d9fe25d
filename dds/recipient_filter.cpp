// Exports sent only to the agents they are for (recipient_filter.hpp).
#include "dds/recipient_filter.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>
#include <cstring>
#include <limits>

#include "dds/topics.hpp"

namespace firl::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

namespace {

// The name fastddsgen gives idl/firl.idl's Export.
const std::string& export_type_name() {
  static const std::string name = TopicTraits<Export>::PubSub().getName();
  return name;
}
std::atomic<size_t> live{0};

class RecipientFilter final : public fdds::IContentFilter {
 public:
  explicit RecipientFilter(uint32_t id) : id_(id) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    return export_is_for(payload.data, payload.length, id_.load());
  }
  void set_id(uint32_t id) { id_ = id; }

 private:
  std::atomic<uint32_t> id_;  // set from a discovery thread while a write may evaluate it
};

// A decimal uint32 and nothing else.
bool parse_id(const char* text, uint32_t& id) {
  if (text == nullptr || *text == '\0' || std::strlen(text) > 10) return false;
  uint64_t v = 0;
  for (const char* c = text; *c != '\0'; ++c) {
    if (*c < '0' || *c > '9') return false;
    v = v * 10 + static_cast<uint64_t>(*c - '0');
  }
  if (v > std::numeric_limits<uint32_t>::max()) return false;
  id = static_cast<uint32_t>(v);
  return true;
}

}  // namespace

std::string recipient_filter_expression(uint32_t id) { return std::to_string(id); }

bool export_is_for(const uint8_t* data, size_t length, uint32_t id) {
  if (data == nullptr || length < 4) return true;
  try {
    // fastcdr only reads through it; its buffer type takes a mutable pointer.
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(const_cast<uint8_t*>(data)), length);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    // idl/firl.idl's Export, in order (tests/unit/test_recipient_filter.cpp checks it against the
    // generated serializer).
    uint32_t u32 = 0;
    uint64_t u64 = 0;
    double f64 = 0.0;
    bool flag = false;
    cdr >> u32 >> u32 >> u32 >> u64;                 // agent_id, episode, round, run
    cdr >> f64 >> f64 >> f64;                        // x, y, zeta
    cdr >> flag;                                     // source
    cdr >> f64 >> f64 >> f64;                        // distance, theta_x, theta_y
    uint32_t n = 0;
    cdr >> n;                                        // features
    if (n > kMaxFeatures || !cdr.jump(n * sizeof(float))) return true;
    cdr >> n;                                        // recipients
    if (n == 0 || n > kMaxRecipients) return true;
    for (uint32_t i = 0; i < n; ++i) {
      cdr >> u32;
      if (u32 == id) return true;
    }
    return false;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return true;
  }
}

ReturnCode_t RecipientFilterFactory::create_content_filter(const char* filter_class_name, const char* type_name,
                                                           const fdds::TopicDataType*, const char* filter_expression,
                                                           const ParameterSeq& filter_parameters,
                                                           fdds::IContentFilter*& filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kRecipientFilterClass) != 0 ||
      type_name == nullptr || type_name != export_type_name() || filter_parameters.length() != 0)
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  if (filter_expression == nullptr)  // only the parameters change, and there are none
    return filter_instance != nullptr ? ReturnCode_t::RETCODE_OK : ReturnCode_t::RETCODE_BAD_PARAMETER;
  uint32_t id = 0;
  if (!parse_id(filter_expression, id)) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  if (filter_instance != nullptr) {
    static_cast<RecipientFilter*>(filter_instance)->set_id(id);  // the map keeps its entries
  } else {
    if (!FilterGate::own_call()) FilterGate::change_coming();  // a writer's: its map gains one next
    filter_instance = new RecipientFilter(id);
    ++live;
  }
  return ReturnCode_t::RETCODE_OK;
}

ReturnCode_t RecipientFilterFactory::delete_content_filter(const char* filter_class_name,
                                                           fdds::IContentFilter* filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kRecipientFilterClass) != 0)
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  if (filter_instance == nullptr) return ReturnCode_t::RETCODE_OK;
  if (!FilterGate::own_call()) FilterGate::change_coming();  // a writer's: its map loses one next
  --live;
  delete static_cast<RecipientFilter*>(filter_instance);
  return ReturnCode_t::RETCODE_OK;
}

size_t RecipientFilterFactory::live_filters() { return live.load(); }

RecipientFilterFactory& recipient_filter_factory() {
  static RecipientFilterFactory* factory = new RecipientFilterFactory;  // leaky, as the gate below
  return *factory;
}

namespace {
// Leaky: a participant that outlives the statics at exit may still call the factory or the gate.
struct GateState {
  using Clock = std::chrono::steady_clock;
  std::mutex mu;
  std::condition_variable cv;
  int writing = 0;
  // The threads whose change is coming or under way, and since when: a change is the thread's
  // own, cleared by the matched callback that follows it in that thread (another thread's
  // callback says nothing of it), or dropped as stale after kWaitMs.
  std::map<std::thread::id, Clock::time_point> pending;
  std::atomic<uint64_t> expired{0};
};
GateState& gate() {
  static GateState* g = new GateState;
  return *g;
}
thread_local bool own_calls = false;
}  // namespace

void FilterGate::begin_write() {
  GateState& g = gate();
  const auto wait = std::chrono::milliseconds(kWaitMs);
  std::unique_lock<std::mutex> lk(g.mu);
  while (!g.pending.empty()) {
    auto oldest = g.pending.begin();
    for (auto it = g.pending.begin(); it != g.pending.end(); ++it)
      if (it->second < oldest->second) oldest = it;
    if (GateState::Clock::now() - oldest->second >= wait) {  // no callback came: go on without it
      g.pending.erase(oldest);
      ++g.expired;
      continue;
    }
    g.cv.wait_until(lk, oldest->second + wait);
  }
  ++g.writing;
}

void FilterGate::end_write() {
  GateState& g = gate();
  {
    std::lock_guard<std::mutex> lk(g.mu);
    --g.writing;
  }
  g.cv.notify_all();
}

void FilterGate::change_coming() {
  GateState& g = gate();
  std::unique_lock<std::mutex> lk(g.mu);
  // Marked first, so that no write begins; then the writes under way end.
  g.pending[std::this_thread::get_id()] = GateState::Clock::now();
  if (!g.cv.wait_for(lk, std::chrono::milliseconds(kWaitMs), [&] { return g.writing == 0; })) ++g.expired;
}

void FilterGate::change_made() {
  GateState& g = gate();
  {
    std::lock_guard<std::mutex> lk(g.mu);
    if (g.pending.erase(std::this_thread::get_id()) == 0) return;
  }
  g.cv.notify_all();
}

uint64_t FilterGate::expired() { return gate().expired.load(); }

FilterGate::OwnCalls::OwnCalls() : was_(own_calls) { own_calls = true; }
FilterGate::OwnCalls::~OwnCalls() { own_calls = was_; }
bool FilterGate::own_call() { return own_calls; }

}  // namespace firl::dds
