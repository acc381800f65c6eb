<?xml version="1.0" encoding="UTF-8"?>
<!-- Opt-in only (README.md says why): loopback.xml plus iceoryx shared memory between the
     processes of this machine. Needs the iceoryx daemon (iox-roudi) running before the run
     starts. Cyclone takes the shared-memory path only for keep-last readers and writers, so
     only `weights` uses it; the keep-all data topics still go over loopback UDP. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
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
    <SharedMemory>
      <Enable>true</Enable>
      <LogLevel>warn</LogLevel>
    </SharedMemory>
  </Domain>
</CycloneDDS>
