<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings for the docking graph on one machine. Camera images (921,600 bytes at
     640x480 bgr8) are larger than Fast DDS's default 512 KiB shared-memory segment, so they
     would go as UDP fragments, and a best-effort subscriber (perception_node) loses a third of
     them on a busy machine. A larger segment keeps whole images in shared memory. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_images</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="dock_graph" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm_images</transport_id>
        <transport_id>udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
