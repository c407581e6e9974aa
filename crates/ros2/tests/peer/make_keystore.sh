#!/usr/bin/env bash
# A DDS Security keystore laid out as SROS2 makes it (`ros2 security create_keystore` +
# `create_enclave`), with OpenSSL's command line only: one CA for identities and permissions,
# governance that admits only authenticated participants and encrypts everything, and an
# enclave ENCLAVE (CN=/ENCLAVE) allowed to publish and subscribe every topic on domains 0–232.
# Usage: make_keystore.sh KEYSTORE ENCLAVE
set -euo pipefail
ks=$1 name=$2
e=$ks/enclaves/$name
mkdir -p "$ks/public" "$ks/private" "$e"
cd "$ks"
openssl ecparam -name prime256v1 -out private/ec.pem
openssl req -x509 -newkey param:private/ec.pem -nodes -keyout private/ca.key.pem \
  -out public/ca.cert.pem -days 3650 -subj "/CN=sros2testCA" 2>/dev/null
cat > private/governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules><domain_rule>
    <domains><id_range><min>0</min><max>232</max></id_range></domains>
    <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
    <enable_join_access_control>true</enable_join_access_control>
    <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
    <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
    <rtps_protection_kind>SIGN</rtps_protection_kind>
    <topic_access_rules><topic_rule>
      <topic_expression>*</topic_expression>
      <enable_discovery_protection>true</enable_discovery_protection>
      <enable_liveliness_protection>true</enable_liveliness_protection>
      <enable_read_access_control>true</enable_read_access_control>
      <enable_write_access_control>true</enable_write_access_control>
      <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
      <data_protection_kind>ENCRYPT</data_protection_kind>
    </topic_rule></topic_access_rules>
  </domain_rule></domain_access_rules>
</dds>
XML
openssl req -newkey param:private/ec.pem -nodes -keyout "$e/key.pem" -out private/req.pem \
  -subj "/CN=\\/$name" 2>/dev/null
openssl x509 -req -days 3650 -in private/req.pem -CA public/ca.cert.pem -CAkey private/ca.key.pem \
  -out "$e/cert.pem" -set_serial 1 2>/dev/null
cat > private/permissions.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions><grant name="/$name">
    <subject_name>CN=/$name</subject_name>
    <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-01-01T00:00:00</not_after></validity>
    <allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics><topic>*</topic></topics></publish>
      <subscribe><topics><topic>*</topic></topics></subscribe>
    </allow_rule>
    <default>DENY</default>
  </grant></permissions>
</dds>
XML
openssl smime -sign -in private/governance.xml -text -out "$e/governance.p7s" \
  -signer public/ca.cert.pem -inkey private/ca.key.pem
openssl smime -sign -in private/permissions.xml -text -out "$e/permissions.p7s" \
  -signer public/ca.cert.pem -inkey private/ca.key.pem
cp public/ca.cert.pem "$e/identity_ca.cert.pem"
cp public/ca.cert.pem "$e/permissions_ca.cert.pem"
