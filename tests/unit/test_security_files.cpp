// dds::security_files: the files each identity uses, from dds.security's folder or paths.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "dds/participant.hpp"
#include "dds/security.hpp"

namespace fs = std::filesystem;
using firl::config::SecurityConfig;
using firl::dds::security_files;

namespace {

// A folder laid out like make_security.sh's (empty files), in a fresh temporary folder.
fs::path make_layout() {
  const fs::path root = fs::temp_directory_path() / ("firl_security_files_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "pki/identities/agent-3");
  fs::create_directories(root / "pki/identities/legacy");
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s", "permissions.p7s",
                        "identities/agent-3/cert.pem", "identities/agent-3/key.pem",
                        "identities/agent-3/permissions.p7s", "identities/legacy/cert.pem",
                        "identities/legacy/key.pem"})
    std::ofstream(root / "pki" / f) << "x";
  return root;
}

}  // namespace

TEST(SecurityFiles, AnIdentityUsesItsFolderAndItsOwnPermissions) {
  const fs::path root = make_layout();
  SecurityConfig c;
  c.dir = (root / "pki").string();
  auto f = security_files(c, "agent-3");
  EXPECT_EQ(f.certificate, (root / "pki/identities/agent-3/cert.pem").string());
  EXPECT_EQ(f.private_key, (root / "pki/identities/agent-3/key.pem").string());
  EXPECT_EQ(f.permissions, (root / "pki/identities/agent-3/permissions.p7s").string());
  EXPECT_EQ(f.governance, (root / "pki/governance.p7s").string());
  EXPECT_EQ(f.identity_ca, (root / "pki/identity_ca.pem").string());
  // Without a permissions document of its own: the folder's (every grant).
  EXPECT_EQ(security_files(c, "legacy").permissions, (root / "pki/permissions.p7s").string());
  // A path given wins over the folder.
  c.permissions = (root / "other.p7s").string();
  EXPECT_EQ(security_files(c, "agent-3").permissions, (root / "other.p7s").string());
  fs::remove_all(root);
}

TEST(SecurityFiles, ARelativeFolderIsTakenFromTheWorkingDirectory) {
  const fs::path root = make_layout();
  const fs::path was = fs::current_path();
  fs::current_path(root);
  SecurityConfig c;
  c.dir = "pki";
  const auto f = security_files(c, "agent-3");
  fs::current_path(was);
  EXPECT_EQ(f.certificate, (fs::canonical(root) / "pki/identities/agent-3/cert.pem").string());
  EXPECT_EQ(f.permissions, (fs::canonical(root) / "pki/identities/agent-3/permissions.p7s").string());
  fs::remove_all(root);
}

TEST(SecurityFiles, AnIdentityMustBeAPlainName) {
  SecurityConfig c;
  c.dir = "pki";
  EXPECT_THROW(security_files(c, ""), firl::dds::DdsError);
  EXPECT_THROW(security_files(c, "../learner"), firl::dds::DdsError);
  // Certificate and key given: no identity folder needed.
  c.certificate = "/a/cert.pem";
  c.private_key = "/a/key.pem";
  EXPECT_EQ(security_files(c, "").certificate, "/a/cert.pem");
}
