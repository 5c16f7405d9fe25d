// Plain <-> generated message conversions, field by field.
#include "dds/topics.hpp"

namespace firl::dds {

namespace {
// The IDL bounds a sequence; say which field of whose message is over it rather than let the
// serializer fail the write without a word.
template <class V>
const V& bounded(const V& v, size_t max, const char* field, uint32_t agent) {
  if (v.size() > max)
    throw WireBoundError(std::string(field) + " of agent " + std::to_string(agent) + " holds " +
                         std::to_string(v.size()) + " values; the DDS type (idl/firl.idl) holds at most " +
                         std::to_string(max));
  return v;
}
}  // namespace

void to_wire(const Perception& in, msg::Perception& out) {
  out.agent_id(in.agent_id);
  out.episode(in.episode);
  out.round(in.round);
  out.run(in.run);
  out.x(in.position.x);
  out.y(in.position.y);
  out.zeta(in.zeta);
  out.neighbours().resize(bounded(in.neighbours, kMaxNeighbours, "perception.neighbours", in.agent_id).size());
  for (size_t i = 0; i < in.neighbours.size(); ++i) {
    out.neighbours()[i].id(in.neighbours[i].id);
    out.neighbours()[i].dx(in.neighbours[i].rel.x);
    out.neighbours()[i].dy(in.neighbours[i].rel.y);
  }
  out.min_policy_version(in.min_policy_version);
  out.nearby(bounded(in.nearby, kMaxNeighbours, "perception.nearby", in.agent_id));
  out.audience(bounded(in.audience, kMaxNeighbours, "perception.audience", in.agent_id));
}
void from_wire(const msg::Perception& in, Perception& out) {
  out.agent_id = in.agent_id();
  out.episode = in.episode();
  out.round = in.round();
  out.run = in.run();
  out.position = {in.x(), in.y()};
  out.zeta = in.zeta();
  out.neighbours.resize(in.neighbours().size());
  for (size_t i = 0; i < in.neighbours().size(); ++i) {
    out.neighbours[i].id = in.neighbours()[i].id();
    out.neighbours[i].rel = {in.neighbours()[i].dx(), in.neighbours()[i].dy()};
  }
  out.min_policy_version = in.min_policy_version();
  out.nearby = in.nearby();
  out.audience = in.audience();
}

void to_wire(const Export& in, msg::Export& out) {
  out.agent_id(in.agent_id);
  out.episode(in.episode);
  out.round(in.round);
  out.run(in.run);
  out.x(in.position.x);
  out.y(in.position.y);
  out.zeta(in.zeta);
  out.source(in.source);
  out.distance(in.distance);
  out.theta_x(in.theta.x);
  out.theta_y(in.theta.y);
  out.features(bounded(in.features, kMaxFeatures, "export.features", in.agent_id));
  out.recipients(bounded(in.recipients, kMaxRecipients, "export.recipients", in.agent_id));
}
void from_wire(const msg::Export& in, Export& out) {
  out.agent_id = in.agent_id();
  out.episode = in.episode();
  out.round = in.round();
  out.run = in.run();
  out.position = {in.x(), in.y()};
  out.zeta = in.zeta();
  out.source = in.source();
  out.distance = in.distance();
  out.theta = {in.theta_x(), in.theta_y()};
  out.features = in.features();
  out.recipients = in.recipients();
}

void to_wire(const Decision& in, msg::Decision& out) {
  out.agent_id(in.agent_id);
  out.episode(in.episode);
  out.round(in.round);
  out.run(in.run);
  out.action(in.action);
  out.explored(in.explored);
  out.policy_version(in.policy_version);
  out.features(bounded(in.features, kMaxFeatures, "decision.features", in.agent_id));
  out.q_values(bounded(in.q_values, kMaxQValues, "decision.q_values", in.agent_id));
}
void from_wire(const msg::Decision& in, Decision& out) {
  out.agent_id = in.agent_id();
  out.episode = in.episode();
  out.round = in.round();
  out.run = in.run();
  out.action = in.action();
  out.explored = in.explored();
  out.policy_version = in.policy_version();
  out.features = in.features();
  out.q_values = in.q_values();
}

void to_wire(const GraphStep& in, msg::GraphStep& out) {
  out.episode(in.episode);
  out.round(in.round);
  out.run(in.run);
  out.last(in.last);
  out.num_nodes(in.num_nodes);
  out.feature_dim(in.feature_dim);
  out.features(in.features);
  out.actions(in.actions);
  out.rewards(in.rewards);
  out.edge_src(in.edge_src);
  out.edge_dst(in.edge_dst);
  out.policy_versions(in.policy_versions);
  out.coverage(in.coverage);
  out.inside(in.inside);
  out.mean_reward(in.mean_reward);
  out.epsilon(in.epsilon);
}
void from_wire(const msg::GraphStep& in, GraphStep& out) {
  out.episode = in.episode();
  out.round = in.round();
  out.run = in.run();
  out.last = in.last();
  out.num_nodes = in.num_nodes();
  out.feature_dim = in.feature_dim();
  out.features = in.features();
  out.actions = in.actions();
  out.rewards = in.rewards();
  out.edge_src = in.edge_src();
  out.edge_dst = in.edge_dst();
  out.policy_versions = in.policy_versions();
  out.coverage = in.coverage();
  out.inside = in.inside();
  out.mean_reward = in.mean_reward();
  out.epsilon = in.epsilon();
}

void to_wire(const WeightsMsg& in, msg::Weights& out) {
  out.version(in.version);
  out.arch(in.arch);
  out.feature_set(in.feature_set);
  out.tensors().resize(in.tensors.size());
  for (size_t i = 0; i < in.tensors.size(); ++i) {
    out.tensors()[i].name(in.tensors[i].name);
    out.tensors()[i].shape(in.tensors[i].shape);
    out.tensors()[i].data(in.tensors[i].data);
  }
  out.checksum(in.checksum);
}
void from_wire(const msg::Weights& in, WeightsMsg& out) {
  out.version = in.version();
  out.arch = in.arch();
  out.feature_set = in.feature_set();
  out.tensors.resize(in.tensors().size());
  for (size_t i = 0; i < in.tensors().size(); ++i) {
    out.tensors[i].name = in.tensors()[i].name();
    out.tensors[i].shape = in.tensors()[i].shape();
    out.tensors[i].data = in.tensors()[i].data();
  }
  out.checksum = in.checksum();
}

void to_wire(const Control& in, msg::Control& out) {
  out.kind(static_cast<uint8_t>(in.kind));
  out.mode(static_cast<uint8_t>(in.mode));
  out.episode(in.episode);
  out.run(in.run);
  out.num_agents(in.num_agents);
  out.seed(in.seed);
  out.epsilon(in.epsilon);
  out.value(in.value);
  out.text(in.text);
}
void from_wire(const msg::Control& in, Control& out) {
  out.kind = static_cast<ControlKind>(in.kind());
  out.mode = static_cast<RunMode>(in.mode());
  out.episode = in.episode();
  out.run = in.run();
  out.num_agents = in.num_agents();
  out.seed = in.seed();
  out.epsilon = in.epsilon();
  out.value = in.value();
  out.text = in.text();
}

void to_wire(const Status& in, msg::Status& out) {
  out.role(static_cast<uint8_t>(in.role));
  out.id(in.id);
  out.episode(in.episode);
  out.round(in.round);
  out.run(in.run);
  out.policy_version(in.policy_version);
  out.updates(in.updates);
  out.loss(in.loss);
  out.rejected(in.rejected);
  out.text(in.text);
}
void from_wire(const msg::Status& in, Status& out) {
  out.role = static_cast<Role>(in.role());
  out.id = in.id();
  out.episode = in.episode();
  out.round = in.round();
  out.run = in.run();
  out.policy_version = in.policy_version();
  out.updates = in.updates();
  out.loss = in.loss();
  out.rejected = in.rejected();
  out.text = in.text();
}

}  // namespace firl::dds
