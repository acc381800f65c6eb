<?xml version="1.0" encoding="UTF-8"?>
<!-- The default: every process of the run on this machine, over the loopback interface.
     Unicast discovery (loopback has no multicast); the participant code adds the run's
     discovery tag and network domain id on top (proto/wire/domain_config.h). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Loopback's MTU is 64 KiB: large datagrams and fragments mean ~40x fewer packets
           for a 512 KB sample batch than the Ethernet-sized defaults. -->
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Every run's processes and every test on the machine take one index each. -->
      <MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>
      <!-- How long a silent participant (killed, cut off) counts as alive; see README.md
           "Leases and dead readers" for why 5 s. -->
      <LeaseDuration>5s</LeaseDuration>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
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
  </Domain>
</CycloneDDS>
