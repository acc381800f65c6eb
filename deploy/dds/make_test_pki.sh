#!/bin/sh
# A throw-away PKI for the secure profile (secure.xml): an identity CA and one identity
# certificate shared by every participant, a permissions CA, and governance and permissions
# documents signed by it. For tests and trials only: keys are unencrypted, and one identity
# for every process means authentication tells "ours" from "not ours", nothing finer.
#
#   deploy/dds/make_test_pki.sh DIR     (then: export UNTHROTTLE_DDS_PKI=DIR)
set -eu

if [ $# -ne 1 ]; then
  echo "usage: $0 DIR" >&2
  exit 2
fi
dir=$1
mkdir -p "$dir"
cd "$dir"
days=3650
subject="/C=NL/O=unthrottle/CN=unthrottle participant"

ca() {  # ca NAME: a self-signed CA key and certificate, NAME_key.pem and NAME.pem
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days "$days" \
    -keyout "$1_key.pem" -out "$1.pem" -subj "/C=NL/O=unthrottle/CN=unthrottle $1" 2>/dev/null
}

ca identity_ca
ca permissions_ca

openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
  -keyout identity_key.pem -out identity.csr -subj "$subject" 2>/dev/null
openssl x509 -req -in identity.csr -CA identity_ca.pem -CAkey identity_ca_key.pem \
  -CAcreateserial -days "$days" -out identity.pem 2>/dev/null
rm -f identity.csr identity_ca.srl

# Domains 0-230: the in-process domain ids participants are given (proto/wire/participant.h).
cat > governance.xml <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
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

not_before=$(date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
cat > permissions.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="unthrottle_participant">
      <subject_name>CN=unthrottle participant,O=unthrottle,C=NL</subject_name>
      <!-- RFC 2253 order, as the access control plugin prints the certificate's subject. -->
      <validity><not_before>${not_before}</not_before><not_after>${not_after}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></publish>
        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML

for document in governance permissions; do
  openssl smime -sign -in "$document.xml" -text -out "$document.p7s" \
    -signer permissions_ca.pem -inkey permissions_ca_key.pem
done
echo "test PKI written to $dir"
