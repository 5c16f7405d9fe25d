#!/usr/bin/env bash
# Test helper for test_security: files of participants that try to get around DDS-Security.
#
#   make_rogue_security.sh PKI_DIR OUT_DIR      (PKI_DIR: made by scripts/make_security.sh)
#
# OUT_DIR/
#   rogue_ca.pem, rogue_ca_key.pem   a CA of the attacker's own
#   foreign/cert.pem, key.pem        an identity with the learner's subject (CN=learner,O=firl),
#                                    signed by the rogue CA instead of the swarm's identity CA
#   bypass_governance.p7s            the swarm's governance with write access control switched
#                                    off, signed by the rogue CA
#   bypass_permissions_ca.pem        the swarm's permissions CA followed by the rogue CA: the
#                                    participant's own checks accept both documents above
#   stranger/cert.pem, key.pem       CN=stranger,O=firl signed by the swarm's identity CA, but
#                                    without a grant in the permissions
set -euo pipefail
pki="$1"
out="$2"
mkdir -p "$out/foreign" "$out/stranger"
cat > "$out/openssl.cnf" <<'CNF'
[req]
distinguished_name = dn
prompt = no
[dn]
[ca_ext]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
CNF
key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }
key "$out/rogue_ca_key.pem"
openssl req -config "$out/openssl.cnf" -new -x509 -sha256 -days 30 -key "$out/rogue_ca_key.pem" \
  -subj "/O=rogue/CN=rogue CA" -extensions ca_ext -out "$out/rogue_ca.pem"
key "$out/foreign/key.pem"
openssl req -config "$out/openssl.cnf" -new -sha256 -key "$out/foreign/key.pem" -subj "/O=firl/CN=learner" \
  -out "$out/foreign.csr"
openssl x509 -req -sha256 -days 30 -in "$out/foreign.csr" -CA "$out/rogue_ca.pem" -CAkey "$out/rogue_ca_key.pem" \
  -set_serial 7 -out "$out/foreign/cert.pem" 2>/dev/null
key "$out/stranger/key.pem"
openssl req -config "$out/openssl.cnf" -new -sha256 -key "$out/stranger/key.pem" -subj "/O=firl/CN=stranger" \
  -out "$out/stranger.csr"
openssl x509 -req -sha256 -days 30 -in "$out/stranger.csr" -CA "$pki/identity_ca.pem" \
  -CAkey "$pki/private/identity_ca_key.pem" -set_serial 9 -out "$out/stranger/cert.pem" 2>/dev/null
sed 's|<enable_write_access_control>true</enable_write_access_control>|<enable_write_access_control>false</enable_write_access_control>|' \
  "$pki/governance.xml" > "$out/bypass_governance.xml"
grep -q '<enable_write_access_control>false' "$out/bypass_governance.xml"
openssl smime -sign -text -in "$out/bypass_governance.xml" -out "$out/bypass_governance.p7s" \
  -signer "$out/rogue_ca.pem" -inkey "$out/rogue_ca_key.pem"
cat "$pki/permissions_ca.pem" "$out/rogue_ca.pem" > "$out/bypass_permissions_ca.pem"
