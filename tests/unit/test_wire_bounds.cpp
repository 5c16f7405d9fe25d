// The round messages' DDS types are bounded (idl/firl.idl, for data-sharing delivery): to_wire
// takes messages up to the bounds whole and refuses a longer one, naming the field and agent.
#include <gtest/gtest.h>

#include <string>

#include "config/config.hpp"
#include "dds/topics.hpp"

using namespace firl;
using firl::dds::WireBoundError;

namespace {
template <class M>
std::string refusal(const M& m) {
  typename dds::TopicTraits<M>::Wire wire;
  try {
    dds::to_wire(m, wire);
  } catch (const WireBoundError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(WireBounds, MessagesAtTheBoundsGoWhole) {
  Perception p;
  p.agent_id = 7;
  p.neighbours.resize(dds::kMaxNeighbours, NeighbourSense{3, {1.5, -2.0}});
  p.nearby.assign(dds::kMaxNeighbours, 9);
  msg::Perception pw;
  dds::to_wire(p, pw);
  Perception back;
  dds::from_wire(pw, back);
  ASSERT_EQ(back.neighbours.size(), dds::kMaxNeighbours);
  EXPECT_EQ(back.neighbours.back().id, 3u);
  EXPECT_EQ(back.neighbours.back().rel.y, -2.0);
  EXPECT_EQ(back.nearby.size(), dds::kMaxNeighbours);

  Decision d;
  d.features.assign(dds::kMaxFeatures, 0.25f);
  d.q_values.assign(dds::kMaxQValues, -1.0f);
  msg::Decision dw;
  dds::to_wire(d, dw);
  EXPECT_EQ(dw.features().size(), dds::kMaxFeatures);
  EXPECT_EQ(dw.q_values().size(), dds::kMaxQValues);
}

TEST(WireBounds, LongerMessagesAreRefusedByName) {
  Perception p;
  p.agent_id = 12;
  p.neighbours.resize(dds::kMaxNeighbours + 1);
  EXPECT_EQ(refusal(p), "perception.neighbours of agent 12 holds 1025 values; the DDS type (idl/firl.idl) holds at most 1024");
  p.neighbours.clear();
  p.nearby.resize(dds::kMaxNeighbours + 5);
  EXPECT_NE(refusal(p).find("perception.nearby of agent 12 holds 1029 values"), std::string::npos);

  Export e;
  e.agent_id = 4;
  e.features.resize(dds::kMaxFeatures + 1);
  EXPECT_NE(refusal(e).find("export.features of agent 4 holds 65 values"), std::string::npos);

  Decision d;
  d.agent_id = 5;
  d.q_values.resize(dds::kMaxQValues + 1);
  EXPECT_NE(refusal(d).find("decision.q_values of agent 5 holds 8193 values"), std::string::npos);
  d.q_values.clear();
  d.features.resize(dds::kMaxFeatures + 2);
  EXPECT_NE(refusal(d).find("decision.features of agent 5 holds 66"), std::string::npos);
}

// Every action of the largest world the config allows has its Q-value on the wire.
TEST(WireBounds, TheLargestActionSetFits) {
  config::WorldConfig w;
  w.headings = 360;
  w.speeds.assign(16, 1.0);
  EXPECT_LE(w.num_actions(), dds::kMaxQValues);
}
