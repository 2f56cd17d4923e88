<!-- Hapticon's default DDS configuration (hapticon::dds::loopbackConfig()): the loopback
     interface only, no multicast, discovery by unicast to 127.0.0.1. A ROS 2 node on the same
     machine sees Hapticon's topics with it: CYCLONEDDS_URI=file://<this file> (docs/dds.md). A test checks that it says what the built-in configuration says. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
