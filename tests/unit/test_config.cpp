#include <gtest/gtest.h>

#include <fstream>

#include "config/config.hpp"

using namespace firl::config;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    load_string(yaml, "t.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, DefaultsAreTheCaseStudy) {
  Config c = load_string("");
  EXPECT_EQ(c.world.num_agents(), 25u);
  EXPECT_EQ(c.world.num_actions(), 54u);
  EXPECT_DOUBLE_EQ(c.world.comm_range, 300.0);
  EXPECT_DOUBLE_EQ(c.world.coverage_range, 75.0);
  EXPECT_DOUBLE_EQ(c.world.threshold, 0.18);
  EXPECT_EQ(c.episode.rounds, 200u);
  EXPECT_EQ(c.episode.episodes, 100u);
  EXPECT_EQ(c.learner.buffer, 1000u);
  EXPECT_EQ(c.learner.batch, 32u);
  EXPECT_DOUBLE_EQ(c.learner.gamma, 0.99);
  EXPECT_EQ(c.learner.target_sync, 200u);
  ASSERT_EQ(c.world.phenomena.size(), 1u);
  EXPECT_DOUBLE_EQ(c.world.phenomena[0].center_x, 750.0);
}

TEST(Config, ShippedDefaultFileLoads) {
  Config c = load_file(std::string(FIRL_SOURCE_DIR) + "/launch/firl.yaml");
  EXPECT_EQ(c.world.num_agents(), 25u);
  EXPECT_EQ(c.method, Method::kFirl);
}

TEST(Config, BadNumberNamesFileLineKeyValue) {
  std::string e;
  try {
    load_file(std::string(FIRL_SOURCE_DIR) + "/launch/bad.yaml");
  } catch (const ConfigError& err) {
    e = err.what();
  }
  EXPECT_NE(e.find("launch/bad.yaml:7: key 'comm_range': expected a positive number, got 'abc'"), std::string::npos)
      << e;
}

TEST(Config, UnknownKeyIsAnError) {
  std::string e = error_of("world:\n  comm_rnage: 300\n");
  EXPECT_NE(e.find("t.yaml:2: key 'comm_rnage': unknown key in 'world'"), std::string::npos) << e;
  e = error_of("wrold: {}\n");
  EXPECT_NE(e.find("key 'wrold': unknown key"), std::string::npos) << e;
}

TEST(Config, BadValuesAreRejectedWithWhatIsAllowed) {
  EXPECT_NE(error_of("method: dqn\n").find("expected one of firl|gnn|mlp, got 'dqn'"), std::string::npos);
  EXPECT_NE(error_of("world:\n  lattice_rows: -3\n").find("key 'lattice_rows': expected an integer in [1, 100], got '-3'"),
            std::string::npos);
  EXPECT_NE(error_of("learner:\n  gamma: 1.5\n").find("key 'gamma': expected a number in [0, 1], got '1.5'"),
            std::string::npos);
  EXPECT_NE(error_of("world:\n  speeds: [0, -5]\n").find("key 'speeds'"), std::string::npos);
  EXPECT_NE(error_of("world:\n  phenomena: []\n").find("non-empty list"), std::string::npos);
  EXPECT_NE(error_of("world:\n  phenomena:\n    - center: [1]\n").find("t.yaml:3: key 'center'"), std::string::npos);
  EXPECT_NE(error_of("learner:\n  batch: 64\n  buffer: 10\n").find("key 'batch'"), std::string::npos);
  EXPECT_NE(error_of("agent:\n  policy: smart\n").find("expected one of learned|field-following|random"),
            std::string::npos);
  EXPECT_NE(error_of("dds:\n  domain: 999\n").find("key 'domain'"), std::string::npos);
  EXPECT_NE(error_of("dds:\n  export_scope: cell\n").find("key 'export_scope': expected one of radio|all, got 'cell'"),
            std::string::npos);
  EXPECT_NE(error_of("dds:\n  export_margin: -1\n").find("key 'export_margin'"), std::string::npos);
  EXPECT_NE(error_of("dds:\n  rematch_after_s: -5\n").find("key 'rematch_after_s'"), std::string::npos);
  EXPECT_NE(error_of("launch:\n  start_gap_ms: -1\n").find("key 'start_gap_ms'"), std::string::npos);
  EXPECT_NE(error_of("dds:\n  export_slack: -2\n").find("key 'export_slack'"), std::string::npos);
  EXPECT_NE(error_of("dds:\n  scope_by: cell\n").find("t.yaml:2: key 'scope_by': expected one of auto|partition|topic, got 'cell'"),
            std::string::npos);
  std::string e = error_of("learner:\n  blas_kernels: Has well\n");
  EXPECT_NE(e.find("t.yaml:2: key 'blas_kernels': expected auto, openblas or an OpenBLAS core name"), std::string::npos)
      << e;
  EXPECT_NE(e.find("got 'Has well'"), std::string::npos) << e;
  EXPECT_NE(error_of("learner:\n  blas_kernels: [Haswell]\n").find("key 'blas_kernels': expected a string"),
            std::string::npos);
  EXPECT_NE(error_of("learner:\n  blas_thread_timeout: 2\n")
                .find("key 'blas_thread_timeout': expected 0 (OpenBLAS's default) or an integer in [4, 30], got '2'"),
            std::string::npos);
  EXPECT_NE(error_of("learner:\n  blas_threads: -1\n").find("key 'blas_threads'"), std::string::npos);
}

TEST(Config, AgentPrefixNamesItsAgents) {
  const Config c = load_string(to_yaml(load_string("world: {lattice_rows: 2, lattice_cols: 3}\n"
                                                   "launch: {agent_prefix: [valgrind, --tool=callgrind], "
                                                   "prefix_agents: [5, 0]}\n")));
  EXPECT_EQ(c.launch.agent_prefix, (std::vector<std::string>{"valgrind", "--tool=callgrind"}));
  EXPECT_EQ(c.launch.prefix_agents, (std::vector<uint32_t>{5, 0}));
  EXPECT_TRUE(load_string("").launch.agent_prefix.empty());
  const std::string six = "world: {lattice_rows: 2, lattice_cols: 3}\nlaunch:\n  agent_prefix: [nice]\n";
  EXPECT_NE(error_of(six + "  prefix_agents: [6]\n")
                .find("t.yaml:4: key 'prefix_agents': expected a list of agent ids in [0, 5], each once, got '[6]'"),
            std::string::npos)
      << error_of(six + "  prefix_agents: [6]\n");
  EXPECT_NE(error_of(six + "  prefix_agents: [1, 1]\n").find("each once"), std::string::npos);
  EXPECT_NE(error_of(six + "  prefix_agents: 1\n").find("key 'prefix_agents': expected a list"), std::string::npos);
  EXPECT_NE(error_of("launch: {prefix_agents: [0]}\n")
                .find("key 'prefix_agents': names the agents started under launch.agent_prefix, which is empty"),
            std::string::npos);
  EXPECT_NE(error_of("launch: {agent_prefix: [\"\", x]}\n").find("key 'agent_prefix': expected a command's words"),
            std::string::npos);
  EXPECT_NE(error_of("launch: {agent_prefix: nice}\n").find("key 'agent_prefix': expected a list of strings"),
            std::string::npos);
}

TEST(Config, ComplexKeyIsAConfigError) {
  // A list or a mapping as a key (found by fuzz/fuzz_config) used to escape as a yaml-cpp
  // conversion exception without file or line.
  std::string e = error_of("world:\n  ? [a, b]\n  : 1\n");
  EXPECT_NE(e.find("t.yaml:2: key 'world': expected plain names as keys, not a list or a mapping, got '[a, b]'"),
            std::string::npos)
      << e;
  e = error_of("{x: 1}: 2\n");
  EXPECT_NE(e.find("t.yaml:1: key 'top level': expected plain names as keys"), std::string::npos) << e;
}

TEST(Config, SyntaxErrorNamesLine) {
  std::string e = error_of("world:\n  comm_range: [1, 2\n");
  EXPECT_NE(e.find("t.yaml:"), std::string::npos);
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
}

TEST(Config, OverlayKeepsLastGoodStateOnError) {
  Config c = load_string("world:\n  comm_range: 250\n");
  const std::string path = ::testing::TempDir() + "/overlay_bad.yaml";
  std::ofstream(path) << "world:\n  comm_range: 100\n  jitter: nope\n";
  EXPECT_THROW(overlay_file(c, path), ConfigError);
  EXPECT_DOUBLE_EQ(c.world.comm_range, 250.0);  // nothing of the bad file was applied
}

TEST(Config, ScenarioOverlayReplacesPhenomena) {
  Config c = load_string("");
  const std::string path = ::testing::TempDir() + "/two.yaml";
  std::ofstream(path) << "world:\n  phenomena:\n    - center: [700, 700]\n    - center: [200, 200]\n"
                         "episode:\n  episodes: 64\n";
  overlay_file(c, path);
  ASSERT_EQ(c.world.phenomena.size(), 2u);
  EXPECT_DOUBLE_EQ(c.world.phenomena[1].center_x, 200.0);
  EXPECT_EQ(c.episode.episodes, 64u);
  EXPECT_DOUBLE_EQ(c.world.comm_range, 300.0);
}

TEST(Config, YamlRoundTripKeepsEveryValue) {
  Config c = load_string("seed: 42\nmethod: mlp\nworld:\n  phenomena:\n    - center_uniform: [200, 800]\n      speed: 5\n"
                         "learner:\n  lr: 0.00025\n  deterministic: false\ndds:\n  interfaces: [10.0.0.1]\n");
  Config d = load_string(to_yaml(c));
  EXPECT_EQ(to_yaml(c), to_yaml(d));
  EXPECT_EQ(d.seed, 42u);
  EXPECT_EQ(d.method, Method::kMlp);
  EXPECT_DOUBLE_EQ(d.learner.lr, 0.00025);
  EXPECT_FALSE(d.learner.deterministic);
  ASSERT_EQ(d.world.phenomena[0].center_uniform.size(), 2u);
  ASSERT_EQ(d.dds.interfaces.size(), 1u);
  EXPECT_EQ(d.dds.export_scope, ExportScope::kRadio);
  EXPECT_EQ(load_string(to_yaml(load_string("dds: {export_scope: all, export_margin: 40}\n"))).dds.export_margin, 40.0);
  EXPECT_EQ(d.dds.export_slack, 8u);
  EXPECT_EQ(load_string(to_yaml(load_string("dds: {export_slack: 2}\n"))).dds.export_slack, 2u);
  EXPECT_EQ(load_string(to_yaml(load_string("dds: {rematch_after_s: 45}\n"))).dds.rematch_after_s, 45.0);
  const Config paced = load_string(to_yaml(load_string("launch: {start_batch: 25, start_gap_ms: 250}\n")));
  EXPECT_EQ(paced.launch.start_batch.value_or(0), 25u);
  EXPECT_EQ(paced.launch.start_gap_ms, 250.0);
  // Unset: batches of 25 through a discovery server, all at once otherwise; a set 0 stays 0.
  EXPECT_FALSE(d.launch.start_batch.has_value());
  EXPECT_EQ(firl::config::start_batch(d), 0u);
  const Config served = load_string("dds: {profile: discovery-server, server: \"127.0.0.1:11811\"}\n");
  EXPECT_EQ(firl::config::start_batch(served), firl::config::kServerStartBatch);
  EXPECT_EQ(firl::config::start_batch(load_string(to_yaml(served))), firl::config::kServerStartBatch);
  const Config at_once =
      load_string(to_yaml(load_string("dds: {profile: discovery-server, server: \"127.0.0.1:11811\"}\nlaunch: {start_batch: 0}\n")));
  EXPECT_EQ(firl::config::start_batch(at_once), 0u);
  EXPECT_EQ(d.dds.scope_by, ScopeBy::kAuto);
  EXPECT_EQ(load_string(to_yaml(load_string("dds: {scope_by: topic}\n"))).dds.scope_by, ScopeBy::kTopic);
  EXPECT_EQ(d.learner.blas_kernels, "auto");
  EXPECT_EQ(d.learner.blas_threads, 2u);
  EXPECT_EQ(d.learner.blas_thread_timeout, 4u);
  EXPECT_EQ(load_string(to_yaml(load_string("learner: {blas_threads: 1, blas_thread_timeout: 0}\n"))).learner.blas_threads,
            1u);
  EXPECT_EQ(load_string(to_yaml(load_string("learner: {blas_kernels: SkylakeX}\n"))).learner.blas_kernels, "SkylakeX");
}

TEST(Config, SecuritySectionIsReadAndValidated) {
  Config off = load_string("");
  EXPECT_FALSE(off.dds.security.enabled);
  Config c = load_string("dds:\n  security:\n    enabled: true\n    dir: /etc/firl/pki\n    identity: agent-3\n");
  EXPECT_TRUE(c.dds.security.enabled);
  EXPECT_EQ(c.dds.security.dir, "/etc/firl/pki");
  EXPECT_EQ(c.dds.security.identity, "agent-3");
  Config d = load_string(to_yaml(c));
  EXPECT_EQ(to_yaml(c), to_yaml(d));
  EXPECT_TRUE(d.dds.security.enabled);
  EXPECT_EQ(d.dds.security.identity, "agent-3");

  std::string e = error_of("dds:\n  security:\n    enabled: true\n    certfile: a.pem\n");
  EXPECT_NE(e.find("t.yaml:4: key 'certfile': unknown key in 'dds.security'"), std::string::npos) << e;
  e = error_of("dds:\n  security:\n    enabled: maybe\n");
  EXPECT_NE(e.find("t.yaml:3: key 'enabled': expected true or false, got 'maybe'"), std::string::npos) << e;
  e = error_of("dds:\n  security:\n    enabled: true\n");
  EXPECT_NE(e.find("key 'dir': expected the folder made by scripts/make_security.sh"), std::string::npos) << e;
  e = error_of("dds:\n  security: on\n");
  EXPECT_NE(e.find("t.yaml:2: key 'dds.security': expected a mapping"), std::string::npos) << e;
  e = error_of("dds:\n  security:\n    dir: pki\n    identity: ../coordinator\n");
  EXPECT_NE(e.find("t.yaml:4: key 'identity': expected a name without '/'"), std::string::npos) << e;
  // Every path given: no folder needed.
  Config p = load_string("dds:\n  security:\n    enabled: true\n    identity_ca: a\n    permissions_ca: b\n"
                         "    governance: c\n    permissions: d\n    certificate: e\n    private_key: f\n");
  EXPECT_EQ(p.dds.security.private_key, "f");
}

TEST(Config, CenterUniformTakesOneRangeOrOnePerAxis) {
  Config c = load_string("world:\n  phenomena:\n    - center_uniform: [0, 2000, 100, 900]\n");
  ASSERT_EQ(c.world.phenomena[0].center_uniform, (std::vector<double>{0, 2000, 100, 900}));
  EXPECT_EQ(load_string(to_yaml(c)).world.phenomena[0].center_uniform, c.world.phenomena[0].center_uniform);
  EXPECT_NE(error_of("world:\n  phenomena:\n    - center_uniform: [0, 1, 2]\n").find("t.yaml:3: key 'center_uniform'"),
            std::string::npos);
  EXPECT_NE(error_of("world:\n  phenomena:\n    - center_uniform: [0, 1, 9, 2]\n").find("each lo <= hi"),
            std::string::npos);
  EXPECT_NE(error_of("world:\n  phenomena:\n    - center_uniform: [5, 1]\n").find("each lo <= hi"), std::string::npos);
}

TEST(ScaleSwarm, MoreAgentsOnAProportionallyLargerArea) {
  Config two = load_string("world:\n  phenomena:\n    - center: [700, 700]\n    - center: [200, 200]\n");
  scale_swarm(two, 100);  // 10 x 10 lattice: the area doubles on both axes, about (0, 0)
  EXPECT_EQ(two.world.lattice_rows, 10u);
  EXPECT_EQ(two.world.lattice_cols, 10u);
  EXPECT_EQ(two.world.num_agents(), 100u);
  EXPECT_DOUBLE_EQ(two.world.lattice_spacing, 200.0);  // same density
  EXPECT_DOUBLE_EQ(two.world.phenomena[0].center_x, 1400.0);
  EXPECT_DOUBLE_EQ(two.world.phenomena[0].center_y, 1400.0);
  EXPECT_DOUBLE_EQ(two.world.phenomena[1].center_x, 400.0);
  EXPECT_DOUBLE_EQ(two.world.phenomena[0].sigma, 100.0);  // sizes unchanged

  Config fixed = load_string("world:\n  phenomena:\n    - center_uniform: [200, 800]\n      speed: 5\n");
  scale_swarm(fixed, 50);  // 5 rows x 10 cols: x doubles, y stays
  EXPECT_EQ(fixed.world.lattice_rows, 5u);
  EXPECT_EQ(fixed.world.lattice_cols, 10u);
  EXPECT_EQ(fixed.world.phenomena[0].center_uniform, (std::vector<double>{400, 1600, 200, 800}));
  EXPECT_DOUBLE_EQ(fixed.world.phenomena[0].speed, 5.0);

  Config same;
  scale_swarm(same, 25);
  EXPECT_EQ(to_yaml(same), to_yaml(Config{}));
}

TEST(ScaleSwarm, AgentCountsWithoutANearSquareLatticeAreNamed) {
  Config c;
  try {
    scale_swarm(c, 47);
    FAIL() << "47 agents accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--agents 47: no lattice"), std::string::npos) << e.what();
  }
  EXPECT_EQ(c.world.num_agents(), 25u);  // unchanged
  EXPECT_THROW(scale_swarm(c, 0), ConfigError);
  scale_swarm(c, 36);
  EXPECT_EQ(c.world.lattice_rows, 6u);
}

// dds.scope_by auto: a topic per agent with the discovery-server profile (its server relays
// endpoints by topic), partitions with the others; partition and topic hold for every profile.
TEST(Config, ScopeByAutoFollowsTheProfile) {
  EXPECT_FALSE(per_agent_topics(load_string("").dds));
  EXPECT_FALSE(per_agent_topics(load_string("dds: {profile: local-shm}\n").dds));
  EXPECT_TRUE(per_agent_topics(load_string("dds: {profile: discovery-server}\n").dds));
  EXPECT_FALSE(per_agent_topics(load_string("dds: {profile: discovery-server, scope_by: partition}\n").dds));
  EXPECT_TRUE(per_agent_topics(load_string("dds: {scope_by: topic}\n").dds));
}

// The export reach widens with fast rounds only with a topic per agent, and by at most comm_range.
TEST(Config, ExportReachCoversTheLeadTimeWithATopicPerAgent) {
  Config topic = load_string("dds: {profile: discovery-server, export_margin: 50, export_lead_ms: 30}\n");
  ASSERT_TRUE(per_agent_topics(topic.dds));
  // Top speed 10 m/s, dt 1 s: two agents close 20 m a round.
  EXPECT_DOUBLE_EQ(export_reach(topic, 0.0), 350.0);    // pace unknown: the margin
  EXPECT_DOUBLE_EQ(export_reach(topic, 33.0), 350.0);   // 30 ms is under a round: the margin
  EXPECT_DOUBLE_EQ(export_reach(topic, 6.0), 400.0);    // 5 rounds: 100 m
  EXPECT_DOUBLE_EQ(export_reach(topic, 0.5), 600.0);    // 60 rounds: capped at comm_range
  topic.dds.export_lead_ms = 0;
  EXPECT_DOUBLE_EQ(export_reach(topic, 6.0), 350.0);    // off
  const Config partition = load_string("dds: {export_margin: 50, export_lead_ms: 30}\n");
  ASSERT_FALSE(per_agent_topics(partition.dds));
  EXPECT_DOUBLE_EQ(export_reach(partition, 6.0), 350.0);
  EXPECT_EQ(load_string(to_yaml(topic)).dds.export_lead_ms, 0.0);
  EXPECT_NE(error_of("dds:\n  export_lead_ms: -1\n").find("key 'export_lead_ms'"), std::string::npos);
}

// An export's audience: comm_range + what two agents close in a round (the next round's Γ uses it).
TEST(Config, ExportAudienceCoversOneRoundOfClosing) {
  Config c = load_string("");
  EXPECT_NEAR(export_audience(c), c.world.comm_range + 2 * 10.0 * 1.0, 1e-6);
  EXPECT_GE(export_audience(c), c.world.comm_range + 2 * 10.0 * 1.0);
  c = load_string("world: {comm_range: 100, dt: 0.5, speeds: [0, 2, 4]}\n");
  EXPECT_NEAR(export_audience(c), 104.0, 1e-6);
  c = load_string("world: {comm_range: 100, speeds: [0]}\n");
  EXPECT_NEAR(export_audience(c), 100.0, 1e-6);
  // Off, on, and kept through to_yaml.
  EXPECT_TRUE(load_string("").dds.filter_exports);
  EXPECT_FALSE(load_string(to_yaml(load_string("dds: {filter_exports: false}\n"))).dds.filter_exports);
  EXPECT_NE(error_of("dds:\n  filter_exports: maybe\n").find("key 'filter_exports'"), std::string::npos);
}

// agent.round_thread: dds by default, main on request, kept through to_yaml, anything else named.
TEST(Config, RoundThreadIsDdsOrMain) {
  EXPECT_EQ(load_string("").agent.round_thread, RoundThread::kDds);
  EXPECT_EQ(load_string(to_yaml(load_string("agent: {round_thread: main}\n"))).agent.round_thread, RoundThread::kMain);
  EXPECT_EQ(load_string(to_yaml(load_string(""))).agent.round_thread, RoundThread::kDds);
  const std::string e = error_of("agent:\n  round_thread: listener\n");
  EXPECT_NE(e.find("key 'round_thread'"), std::string::npos) << e;
  EXPECT_NE(e.find("listener"), std::string::npos) << e;
}
