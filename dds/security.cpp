#include "dds/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "dds/participant.hpp"

namespace firl::dds {

namespace {

namespace fs = std::filesystem;

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
void free_bio(BIO* b) { BIO_free(b); }
void free_cert_stack(STACK_OF(X509) * s) { sk_X509_pop_free(s, X509_free); }
using Bio = std::unique_ptr<BIO, Deleter<BIO, free_bio>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Certs = std::unique_ptr<STACK_OF(X509), Deleter<STACK_OF(X509), free_cert_stack>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

[[noreturn]] void fail(const std::string& what) { throw DdsError("dds.security: " + what); }

// OpenSSL's reason for the last failure (and clears its error queue).
std::string openssl_reason() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "no details";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

std::string read_file(const std::string& what, const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail("the " + what + " '" + path + "' does not exist");
  if (fs::is_directory(path, ec)) fail("the " + what + " '" + path + "' is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in) fail("cannot read the " + what + " '" + path + "'");
  return ss.str();
}

Bio memory_bio(const std::string& text) { return Bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size()))); }

// Every certificate of a PEM file (a CA file may hold several); at least one.
Certs read_certs(const std::string& what, const std::string& path) {
  const std::string text = read_file(what, path);
  Bio bio = memory_bio(text);
  Certs certs(sk_X509_new_null());
  while (X509* c = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)) sk_X509_push(certs.get(), c);
  ERR_clear_error();  // the end of the file reads as an error
  if (sk_X509_num(certs.get()) == 0) fail("the " + what + " '" + path + "' is not a PEM X.509 certificate");
  return certs;
}

std::string subject_of(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(out.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

// A distinguished name as a sorted list of "KEY=value" (keys upper case, blanks around ',' and
// '=' dropped), so that "CN=a,O=b", "O=b, CN=a" and "cn = a,o=b" compare equal.
std::vector<std::string> dn_parts(const std::string& dn) {
  std::vector<std::string> parts;
  std::stringstream ss(dn);
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    const auto e = s.find_last_not_of(" \t\r\n");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  for (std::string part; std::getline(ss, part, ',');) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) continue;
    std::string key = trim(part.substr(0, eq));
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::toupper(c); });
    parts.push_back(key + "=" + trim(part.substr(eq + 1)));
  }
  std::sort(parts.begin(), parts.end());
  return parts;
}

// The signed text of an S/MIME document, verified against the certificates in `signers` (as
// Fast DDS does: the signer is one of them, no chain, no certificates from the document).
std::string verified_smime(const std::string& what, const std::string& path, STACK_OF(X509) * signers,
                           const std::string& ca_path) {
  const std::string text = read_file(what, path);
  Bio in = memory_bio(text);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content));
  Bio content_owner(content);
  if (!p7) fail("the " + what + " '" + path + "' is not an S/MIME signed document (" + openssl_reason() + ")");
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), signers, nullptr, content, out.get(), PKCS7_TEXT | PKCS7_NOVERIFY | PKCS7_NOINTERN) != 1)
    fail("the " + what + " '" + path + "' is not signed by the permissions CA '" + ca_path + "' (" + openssl_reason() +
         ")");
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(out.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

std::string file_uri(const std::string& path) { return "file://" + path; }

std::string absolute(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

}  // namespace

std::string security_identity(const config::SecurityConfig& cfg, const std::string& role_default) {
  if (!cfg.identity.empty()) return cfg.identity;
  if (const char* env = std::getenv("FIRL_IDENTITY"); env && *env) return env;
  return role_default;
}

SecurityFiles security_files(const config::SecurityConfig& cfg, const std::string& identity) {
  SecurityFiles f;
  f.identity = identity;
  const fs::path dir = cfg.dir;
  auto pick = [&](const std::string& given, const fs::path& fallback) {
    return absolute(given.empty() ? (dir / fallback).string() : given);
  };
  f.identity_ca = pick(cfg.identity_ca, "identity_ca.pem");
  f.permissions_ca = pick(cfg.permissions_ca, "permissions_ca.pem");
  f.governance = pick(cfg.governance, "governance.p7s");
  if (cfg.certificate.empty() || cfg.private_key.empty()) {
    if (identity.empty())
      fail("no identity for this process: pass --identity NAME, set FIRL_IDENTITY or dds.security.identity "
           "(NAME is a folder of " + (dir / "identities").string() + ")");
    if (identity.find_first_of("/\\") != std::string::npos || identity == "." || identity == "..")
      fail("identity '" + identity + "': expected a name without '/' (a folder of " + (dir / "identities").string() +
           ")");
  }
  const fs::path mine = fs::path("identities") / identity;  // relative to dir
  f.certificate = pick(cfg.certificate, mine / "cert.pem");
  f.private_key = pick(cfg.private_key, mine / "key.pem");
  // The identity's own permissions document (its grant only: what it presents to its peers),
  // else the folder's document of every grant.
  std::error_code ec;
  const bool own = !identity.empty() && fs::exists(dir / mine / "permissions.p7s", ec);
  f.permissions = pick(cfg.permissions, own ? mine / "permissions.p7s" : fs::path("permissions.p7s"));
  return f;
}

std::string check_security_files(const SecurityFiles& f) {
  const Certs identity_cas = read_certs("identity CA certificate", f.identity_ca);
  const Certs permissions_cas = read_certs("permissions CA certificate", f.permissions_ca);
  const Certs mine = read_certs("certificate of identity '" + f.identity + "'", f.certificate);
  X509* cert = sk_X509_value(mine.get(), 0);
  const std::string subject = subject_of(cert);

  // The private key, and that it is the certificate's.
  {
    const std::string text = read_file("private key of identity '" + f.identity + "'", f.private_key);
    Bio bio = memory_bio(text);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail("the private key '" + f.private_key + "' is not a PEM private key without a passphrase (" +
                   openssl_reason() + ")");
    if (X509_check_private_key(cert, key.get()) != 1) {
      ERR_clear_error();
      fail("the private key '" + f.private_key + "' does not belong to the certificate '" + f.certificate + "'");
    }
  }

  // The certificate chains to the identity CA and is valid now.
  {
    Store store(X509_STORE_new());
    for (int i = 0; i < sk_X509_num(identity_cas.get()); ++i) X509_STORE_add_cert(store.get(), sk_X509_value(identity_cas.get(), i));
    StoreCtx ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert, mine.get());
    if (X509_verify_cert(ctx.get()) != 1)
      fail("the certificate '" + f.certificate + "' (" + subject + ") is not accepted by the identity CA '" +
           f.identity_ca + "': " + X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
  }

  // Governance and permissions are signed by the permissions CA; a grant names this subject.
  verified_smime("governance file", f.governance, permissions_cas.get(), f.permissions_ca);
  const std::string perms = verified_smime("permissions file", f.permissions, permissions_cas.get(), f.permissions_ca);
  const std::vector<std::string> want = dn_parts(subject);
  bool granted = false;
  for (size_t at = perms.find("<subject_name>"); at != std::string::npos && !granted;
       at = perms.find("<subject_name>", at + 1)) {
    const size_t b = at + std::string("<subject_name>").size();
    const size_t e = perms.find("</subject_name>", b);
    if (e == std::string::npos) break;
    granted = dn_parts(perms.substr(b, e - b)) == want;
  }
  if (!granted)
    fail("the permissions file '" + f.permissions + "' has no grant for the subject '" + subject + "' of the certificate '" +
         f.certificate + "'");
  return subject;
}

std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& f) {
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(f.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(f.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file_uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(f.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", file_uri(f.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file_uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace firl::dds
