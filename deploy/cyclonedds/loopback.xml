<?xml version="1.0" encoding="UTF-8"?>
<!--
  Sightline's default Cyclone DDS configuration: this machine only.
  Used by every binary and test when CYCLONEDDS_URI is unset
  (sightline::api::ensure_dds_config). See docs/api.md "DDS configuration".

  - Interface lo only, no multicast: nothing is sent to any other host.
  - Unicast discovery needs a participant index per process (its ports are
    derived from it) and peers to announce to; the peer 127.0.0.1 is probed at
    every index up to MaxAutoParticipantIndex. The default maximum (9) makes
    the 11th process of a domain fail to start; 64 leaves room for a server,
    tools and dozens of agents or test processes.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
