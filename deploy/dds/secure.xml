<?xml version="1.0" encoding="UTF-8"?>
<!-- multihost.xml with DDS Security: participants authenticate with certificates (builtin
     PKI-DH plugin), discovery, liveliness and data are encrypted (builtin AES-GCM-GMAC), and
     the governance and permissions documents decide who may join and publish. The files
     come from $UNTHROTTLE_DDS_PKI (deploy/dds/make_test_pki.sh makes a test set; README.md
     says what a real deployment replaces). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>
      <!-- How long a silent participant (killed, cut off) counts as alive; see README.md
           "Leases and dead readers" for why 5 s. -->
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default" max="4MiB"/>
      <SocketSendBufferSize min="default" max="4MiB"/>
      <!-- Fixed, not adaptive: a killed reader stays matched until its lease ends, and a
           kept-all writer blocks once that much is unacknowledged; 2 MB holds what a writer
           sends in the meantime. See README.md "Leases and dead readers". -->
      <Watermarks>
        <WhcHigh>2MB</WhcHigh>
        <WhcHighInit>2MB</WhcHighInit>
        <WhcAdaptive>false</WhcAdaptive>
      </Watermarks>
    </Internal>
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication"
                 finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:${UNTHROTTLE_DDS_PKI:?must name the folder of the secure profile certificates, see deploy/dds/README.md}/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:${UNTHROTTLE_DDS_PKI}/identity.pem</IdentityCertificate>
        <PrivateKey>file:${UNTHROTTLE_DDS_PKI}/identity_key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control"
                 finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:${UNTHROTTLE_DDS_PKI}/permissions_ca.pem</PermissionsCA>
        <Governance>file:${UNTHROTTLE_DDS_PKI}/governance.p7s</Governance>
        <Permissions>file:${UNTHROTTLE_DDS_PKI}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto"
                 finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
