<?xml version="1.0" encoding="UTF-8"?>
<!-- One run across several machines over UDP: unicast discovery only (many networks, cloud
     ones especially, drop multicast). The hosts come from ParticipantOptions.peers (the run
     config's dds.peers): list every host of the run, this one included, by an address on
     the network interface Cyclone picks. -->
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
      <!-- Every role process (and every run in a process) on a host takes one index; peers
           are probed at each index up to this one, on every listed host. -->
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
  </Domain>
</CycloneDDS>
