<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for a real network: robots and the base station
  on one radio network. Select it explicitly on every host:

    export CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/multihost.xml

  Edit before use (docs/api.md "DDS configuration"):
  - NetworkInterface: the radio interface of this host (e.g. wlan0, or a
    mesh radio's interface); one per host, not "auto", so that DDS never
    wanders onto a docker bridge or a second NIC.
  - Mesh radios often drop or rate-limit multicast, so discovery is unicast
    to the listed peers (every robot and the base station). Where multicast
    works, set AllowMulticast to "spdp" and the Peers list may go.
  - Links drop for minutes: the lease lets a silent peer stay known for 60 s
    (the default 10 s would tear down and rebuild every match on each short
    outage); transient-local topics resend the latest state when it returns.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="wlan0"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- One DDSI message per radio frame: a lost IP fragment of Cyclone's
           default 14 KB datagrams loses all of it. -->
      <MaxMessageSize>1456B</MaxMessageSize>
      <FragmentSize>1344B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <!-- The base station and every robot; hostnames or addresses. -->
        <Peer address="192.168.10.1"/>
        <Peer address="192.168.10.11"/>
        <Peer address="192.168.10.12"/>
        <Peer address="192.168.10.13"/>
      </Peers>
      <LeaseDuration>60s</LeaseDuration>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
