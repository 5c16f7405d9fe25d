// Perceptions' and exports' DDS types are bounded (idl/firl.idl, for data-sharing delivery): to_wire
// takes messages up to the bounds whole and refuses a longer one, naming the field and agent.
#include <gtest/gtest.h>

#include <string>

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

  Export e;
  e.features.assign(dds::kMaxFeatures, 0.25f);
  msg::Export ew;
  dds::to_wire(e, ew);
  EXPECT_EQ(ew.features().size(), dds::kMaxFeatures);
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
}
