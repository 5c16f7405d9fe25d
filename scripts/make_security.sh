#!/usr/bin/env bash
# Makes the DDS-Security files of one firl swarm with the openssl CLI (see docs/deploy.md):
#
#   scripts/make_security.sh [--force] OUT_DIR [N_AGENTS]      (N_AGENTS default 25)
#
# OUT_DIR/
#   identity_ca.pem       identity CA certificate: signs every process's certificate
#   permissions_ca.pem    permissions CA certificate: signs governance and permissions
#   governance.xml/.p7s   domain rules (plain, and S/MIME signed: the one DDS reads)
#   permissions.xml/.p7s  every identity's grant (plain, and S/MIME signed)
#   identities/NAME/cert.pem, key.pem, permissions.xml/.p7s   one identity per process (its
#                         certificate, key and a permissions document with its grant only):
#                         coordinator, learner, recorder, viewer, agent-0 .. agent-(N-1), and
#                         `agent` for agents started with --id auto
#   private/              the two CA keys: keep them off the devices
#
# Keys are EC P-256, signatures ECDSA-SHA256; certificates and grants are valid for 10 years.
# Governance: authenticated participants only (join access control), discovery and liveliness
# encrypted, every firl/* topic read- and write-controlled with its data and metadata encrypted
# (AES-GCM). Grants: only the learner publishes weights; agents publish decisions, status and
# exports (in their own partition firl/export/<id> only) and read their own perception partition
# firl/agent/<id> and every export partition; the coordinator publishes perceptions
# (firl/agent/*), control and graph steps; recorder and viewer subscribe (the recorder publishes status).
set -euo pipefail

force=0
if [[ "${1:-}" == "--force" ]]; then force=1; shift; fi
if [[ $# -lt 1 || $# -gt 2 ]]; then
  echo "usage: $0 [--force] OUT_DIR [N_AGENTS]" >&2
  exit 2
fi
out="$1"
n="${2:-25}"
if ! [[ "$n" =~ ^[0-9]+$ ]] || (( n < 1 || n > 10000 )); then
  echo "$0: N_AGENTS: expected an integer in [1, 10000], got '$n'" >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "$0: the openssl command is missing (apt-get install openssl)" >&2; exit 1; }
if [[ -e "$out/identity_ca.pem" && $force -eq 0 ]]; then
  echo "$0: $out already holds a PKI (identity_ca.pem); remove it or pass --force" >&2
  exit 1
fi

mkdir -p "$out/identities" "$out/private"
chmod 700 "$out/private"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
days=3650
not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

# A minimal openssl config, so the result does not depend on the machine's openssl.cnf.
cat > "$work/openssl.cnf" <<'CNF'
[req]
distinguished_name = dn
prompt = no
[dn]
[ca_ext]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
[leaf_ext]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
CNF

new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; chmod 600 "$1"; }

# Self-signed CA: make_ca NAME "SUBJECT"
make_ca() {
  new_key "$out/private/$1_key.pem"
  openssl req -config "$work/openssl.cnf" -new -x509 -sha256 -days "$days" -key "$out/private/$1_key.pem" \
    -subj "$2" -extensions ca_ext -out "$out/$1.pem"
}
make_ca identity_ca "/O=firl/CN=firl identity CA"
make_ca permissions_ca "/O=firl/CN=firl permissions CA"

# One identity: make_identity NAME (subject CN=NAME,O=firl, signed by the identity CA)
serial=1
make_identity() {
  local dir="$out/identities/$1"
  mkdir -p "$dir"
  new_key "$dir/key.pem"
  openssl req -config "$work/openssl.cnf" -new -sha256 -key "$dir/key.pem" -subj "/O=firl/CN=$1" -out "$work/$1.csr"
  serial=$((serial + 1))
  openssl x509 -req -sha256 -days "$days" -in "$work/$1.csr" -CA "$out/identity_ca.pem" \
    -CAkey "$out/private/identity_ca_key.pem" -set_serial "$serial" -extfile "$work/openssl.cnf" \
    -extensions leaf_ext -out "$dir/cert.pem" 2>/dev/null
}
names=(coordinator learner recorder viewer agent)
for ((i = 0; i < n; ++i)); do names+=("agent-$i"); done
for name in "${names[@]}"; do make_identity "$name"; done

# ---- governance ----
domains='<domains><id_range><min>0</min><max>232</max></id_range></domains>'
cat > "$out/governance.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>firl/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML

# ---- permissions ----
# Fast DDS decides an endpoint by the first allow rule that names its topic, and checks its
# partitions against that rule's criteria only: so each rule below has one criteria, and a topic
# appears once per direction in a grant.
#   allow publish|subscribe PARTITION TOPIC...   (PARTITION "" is the default partition)
allow() {
  local kind="$1" partition="$2"; shift 2
  printf '    <allow_rule>\n      %s\n      <%s><topics>' "$domains" "$kind"
  for t in "$@"; do printf '<topic>firl/%s</topic>' "$t"; done
  printf '</topics>'
  [[ -n "$partition" ]] && printf '<partitions><partition>%s</partition></partitions>' "$partition"
  printf '</%s>\n    </allow_rule>\n' "$kind"
}
grant() {  # grant NAME RULES...
  local name="$1"; shift
  printf '  <grant name="%s">\n    <subject_name>CN=%s,O=firl</subject_name>\n' "$name" "$name"
  printf '    <validity><not_before>%s</not_before><not_after>%s</not_after></validity>\n' "$not_before" "$not_after"
  printf '%s\n' "$@"
  printf '    <default>DENY</default>\n  </grant>\n'
}
# Agents write exports in their own partition (firl/export/<id>) and read any agent's (the
# radio decides whose); they read perceptions of their own partition (firl/agent/<id>). With
# dds.scope_by topic the same on topics of their own: firl/export/<id>, firl/perception/<id>. The
# identity `agent` (--id auto: the id is known only after joining) has the patterns instead.
agent_grant() {  # agent_grant NAME ID (ID: the agent's id, or '*')
  grant "$1" "$(allow publish "" decision status "export/$2")" "$(allow publish "firl/export/$2" export)" \
    "$(allow subscribe "" control weights 'export/*' "perception/$2")" "$(allow subscribe 'firl/export/*' export)" \
    "$(allow subscribe "firl/agent/$2" perception)"
}
# Recorder and viewer read everything, the partitioned topics through any partition (and the
# per-agent topics of dds.scope_by topic); the recorder also publishes its status (whether it
# has matched every writer: --wait-recorder).
reader_grant() {  # reader_grant NAME [EXTRA_RULE]
  grant "$1" "$(allow subscribe "" control decision graph_step weights status 'perception/*' 'export/*')" \
    "$(allow subscribe '*' perception export)" ${2:+"$2"}
}
# Every grant goes to its identity's own permissions document (what that process presents in
# the authentication handshake: one grant, not the whole swarm's) and to permissions.xml (all).
mkdir -p "$work/grants"
{
  grant coordinator "$(allow publish "" control graph_step status 'perception/*')" \
    "$(allow publish 'firl/agent/*' perception)" \
    "$(allow subscribe "" status decision weights 'export/*')" "$(allow subscribe 'firl/export/*' export)" \
    > "$work/grants/coordinator"
  grant learner "$(allow publish "" weights status)" "$(allow subscribe "" graph_step control)" > "$work/grants/learner"
  reader_grant recorder "$(allow publish "" status)" > "$work/grants/recorder"
  reader_grant viewer > "$work/grants/viewer"
  agent_grant agent '*' > "$work/grants/agent"
  for ((i = 0; i < n; ++i)); do agent_grant "agent-$i" "$i" > "$work/grants/agent-$i"; done
}
permissions_doc() {  # permissions_doc GRANT_FILE...: a permissions document of these grants
  cat <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
<permissions>
XML
  cat "$@"
  printf '</permissions>\n</dds>\n'
}
all_grants=()
for name in "${names[@]}"; do all_grants+=("$work/grants/$name"); done
permissions_doc "${all_grants[@]}" > "$out/permissions.xml"
for name in "${names[@]}"; do permissions_doc "$work/grants/$name" > "$out/identities/$name/permissions.xml"; done

# ---- sign them with the permissions CA (S/MIME, text mode: what Fast DDS verifies) ----
sign() {  # sign DIR/DOC: DIR/DOC.xml -> DIR/DOC.p7s
  openssl smime -sign -text -in "$1.xml" -out "$1.p7s" -signer "$out/permissions_ca.pem" \
    -inkey "$out/private/permissions_ca_key.pem"
}
sign "$out/governance"
sign "$out/permissions"
for name in "${names[@]}"; do sign "$out/identities/$name/permissions"; done
echo "DDS-Security files for ${#names[@]} identities (agents 0..$((n - 1))) in $out"
