// DDS-Security for firl's participants (dds.security in the config): which files a process uses,
// a check of those files with an error naming the file at fault (Fast DDS alone reports most
// problems as a participant it cannot create), and the Fast DDS properties that switch on the
// builtin plugins: authentication builtin.PKI-DH, access control builtin.Access-Permissions,
// cryptography builtin.AES-GCM-GMAC.
//
// Layout of the folder (scripts/make_security.sh makes it):
//   <dir>/identity_ca.pem  <dir>/permissions_ca.pem  <dir>/governance.p7s  <dir>/permissions.p7s
//   <dir>/identities/<identity>/cert.pem  key.pem  permissions.p7s (its grant only; when missing,
//   the identity uses <dir>/permissions.p7s)
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "config/config.hpp"

namespace firl::dds {

// The files one participant uses (absolute paths).
struct SecurityFiles {
  std::string identity;  // the identity's name (a folder of <dir>/identities)
  std::string identity_ca;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
  std::string certificate;
  std::string private_key;
};

// The identity of this process: cfg.identity (the config, or --identity), else $FIRL_IDENTITY,
// else `role_default` (e.g. "coordinator", "agent-3"). Empty when none names one.
std::string security_identity(const config::SecurityConfig& cfg, const std::string& role_default);

// The files of `identity`: each path of cfg, or its default in cfg.dir. Throws DdsError when a
// certificate or key must come from the identity and `identity` is empty or not a plain name.
SecurityFiles security_files(const config::SecurityConfig& cfg, const std::string& identity);

// Checks what Fast DDS needs, so that a bad file is an error naming it: every file is readable;
// the CA files and the certificate are PEM X.509; the key is a PEM private key that belongs to the
// certificate; the certificate is signed by the identity CA and valid now; governance and
// permissions are S/MIME documents signed by the permissions CA; the permissions grant something
// to the certificate's subject. Returns that subject (RFC 2253). Throws DdsError.
std::string check_security_files(const SecurityFiles& files);

// The Fast DDS participant properties (dds.sec.*) that enable the builtin plugins with these
// files, as (name, value) pairs with file:// URIs.
std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& files);

}  // namespace firl::dds
