// `firl view` in a real browser: a 3 x 3 swarm of firl-agent processes (field-following) with a
// firl-coordinator in eval mode and a long episode, the viewer on a free port, and Debian's
// chromium (headless, driven by playwright-core from npm) loading the page. The page must draw
// as many agents as the swarm has (the canvas publishes its drawn-agent count in the DOM) with
// no agent missing; a screenshot stays in the build tree (<build>/tests/artifacts/).
// Skipped (with the reason) when chromium, node or npm is missing or npm cannot install.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "harness.hpp"

using namespace firl;
using namespace firl::testing;
namespace fs = std::filesystem;

namespace {

std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = p.find(':', start);
    const std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!dir.empty() && ::access((dir + "/" + name).c_str(), X_OK) == 0) return dir + "/" + name;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return "";
}

// The node script and its playwright-core, installed into <build>/tests/view_browser at test
// time (never in the source tree). Returns "" on success, else why not.
std::string prepare_node_dir(const std::string& npm, const std::string& dir) {
  fs::create_directories(dir);
  for (const char* f : {"package.json", "check_view.mjs"})
    fs::copy_file(source(std::string("tests/integration/view_browser/") + f), dir + "/" + f,
                  fs::copy_options::overwrite_existing);
  if (fs::exists(dir + "/node_modules/playwright-core/package.json")) return "";
  const std::string log = dir + "/npm_install.log";
  launch::Child npm_install({npm, "install", "--no-audit", "--no-fund", "--loglevel=error", "--prefix", dir}, {}, log);
  if (!npm_install.wait(std::chrono::seconds(240))) {
    npm_install.stop();
    return "npm install timed out (see " + log + ")";
  }
  if (npm_install.status() != 0 || !fs::exists(dir + "/node_modules/playwright-core/package.json"))
    return "npm install of playwright-core failed: " + slurp(log);
  return "";
}

}  // namespace

TEST(ViewBrowser, PageDrawsEveryAgentOfTheSwarm) {
  const std::string chromium = std::getenv("FIRL_CHROMIUM") ? std::getenv("FIRL_CHROMIUM") : "/usr/bin/chromium";
  if (::access(chromium.c_str(), X_OK) != 0)
    GTEST_SKIP() << "no chromium at " << chromium << " (apt-get install chromium; or set FIRL_CHROMIUM)";
  const std::string node = find_program("node"), npm = find_program("npm");
  if (node.empty() || npm.empty()) GTEST_SKIP() << "node or npm not on PATH (Debian: apt-get install nodejs npm)";
  const std::string js = launch::self_dir() + "/view_browser";
  if (const std::string why = prepare_node_dir(npm, js); !why.empty()) GTEST_SKIP() << why;

  const std::string dir = run_dir("view_browser");
  const std::string artifacts = launch::self_dir() + "/artifacts";
  fs::create_directories(artifacts);
  const std::string shot = artifacts + "/view_browser.png";
  fs::remove(shot);
  const std::string cfg = dir + "/swarm.yaml";
  // The phenomenon in the middle of the lattice, so that some agents are inside.
  std::ofstream(cfg) << "world: {lattice_rows: 3, lattice_cols: 3, phenomena: [{center: [300, 300]}]}\n"
                        "episode: {rounds: 100000, episodes: 1}\n"
                        "agent: {policy: field-following}\n"
                        "coordinator: {discovery_timeout_s: 60, decision_deadline_ms: 300}\n";
  const std::map<std::string, std::string> env = {{"FIRL_DOMAIN", "211"}};
  const uint32_t n = 9;

  // The viewer first, so it sees the episode start.
  launch::Child view({bin("firl-view"), "view", "--config", cfg, "--port", "0", "--port-file", dir + "/port"}, env,
                     dir + "/view.log");
  std::vector<launch::Child> agents;
  for (uint32_t i = 0; i < n; ++i)
    agents.emplace_back(std::vector<std::string>{bin("firl-agent"), "--config", cfg, "--id", std::to_string(i),
                                                 "--agent-policy", "field-following"},
                        env, dir + "/agent_" + std::to_string(i) + ".log");
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--agent-policy",
                             "field-following", "--episodes", "1", "--out", dir + "/out", "--quiet"},
                            env, dir + "/coordinator.log");

  ASSERT_TRUE(eventually([&] { return fs::exists(dir + "/port"); }, std::chrono::seconds(30))) << slurp(dir + "/view.log");
  const std::string port = slurp(dir + "/port").substr(0, slurp(dir + "/port").find('\n'));
  const std::string url = "http://127.0.0.1:" + port + "/";

  launch::Child browser({node, js + "/check_view.mjs", url, std::to_string(n), shot, "150"},
                        {{"FIRL_CHROMIUM", chromium}}, dir + "/browser.log");
  ASSERT_TRUE(browser.wait(std::chrono::seconds(330))) << slurp(dir + "/browser.log");
  const std::string out = slurp(dir + "/browser.log");
  if (browser.status() == 3) GTEST_SKIP() << "chromium did not start: " << out;
  EXPECT_EQ(browser.status(), 0) << out << "\n--- view:\n" << slurp(dir + "/view.log") << "\n--- coordinator:\n"
                                 << slurp(dir + "/coordinator.log");
  EXPECT_NE(out.find("\"drawn\":" + std::to_string(n) + ","), std::string::npos) << out;
  EXPECT_NE(out.find("\"missing\":\"none\""), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(shot) && fs::file_size(shot) > 1000) << "no screenshot at " << shot;
  std::printf("screenshot: %s\n%s", shot.c_str(), out.c_str());

  // The swarm and the viewer are still running: both were alive the whole time.
  EXPECT_TRUE(coordinator.running()) << slurp(dir + "/coordinator.log");
  EXPECT_TRUE(view.running()) << slurp(dir + "/view.log");
  coordinator.stop();
  for (auto& a : agents) a.stop();
  EXPECT_EQ(view.stop(), 0) << slurp(dir + "/view.log");  // SIGTERM: clean exit
}
