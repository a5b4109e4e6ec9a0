<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile for 848x480 / 90 Hz depth streams between processes on one host.
  The built-in shared-memory transport has 0.5 MB segments: a 814 KB depth image does not fit
  and falls back to fragmented UDP, where the kernel's socket buffers drop frames under load.
  A 32 MB segment carries every frame through shared memory; UDPv4 stays for discovery and for
  other hosts. zcbf-assist sets FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE
  to this file for the processes it starts unless the caller already set one.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>zcbf_shm</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>zcbf_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="zcbf_assist_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>zcbf_shm</transport_id>
        <transport_id>zcbf_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
