<?xml version="1.0" encoding="UTF-8" ?>
<!-- firl's Fast DDS 2.x profiles. Participants: `local` (default: UDP on 127.0.0.1 only),
     `local-shm` (shared memory + UDP on 127.0.0.1 only), `local-udp` (UDP on 127.0.0.1 only: the
     coordinator with `local` or `local-shm`, see dds/participant.hpp; tests that must cross the
     UDP stack), `network` (UDP on
     the interfaces named in the config, multicast discovery), `discovery-server` (client of a Fast DDS
     Discovery Server whose address comes from the config). No profile uses Fast DDS's unrestricted
     builtin transports: firl never sends on an interface it was not told to use.
     Writer/reader profiles are named after the topic they serve (dds/topics.hpp). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- 2 MB: six weights messages of the case study's GNN (325 KB) in flight. Every reader maps
           the writer's segment, and the pages it touches count in its RSS: with 8 MB an agent
           reached 42 MB in a full training, 8 MB of it the learner's segment. -->
      <transport_descriptor>
        <transport_id>firl_shm</transport_id>
        <type>SHM</type>
        <segment_size>2097152</segment_size>
      </transport_descriptor>
      <!-- Receive buffers of 4 MB (the kernel caps them at net.core.rmem_max): with the default
           (net.core.rmem_default, 208 KB) a reader whose thread was descheduled under load lost
           best-effort samples of a burst (a replay at rate 10 in CI: 12 of 189 exports). -->
      <transport_descriptor>
        <transport_id>firl_udp_loopback</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <!-- network and discovery-server: the interface list is replaced by the config's
           dds.interfaces at start. 4 MB receive buffers as above: with the default, N = 200
           clients of a discovery server on one host dropped 11 189 datagrams at the coordinator
           and 43 218 at the server in their start-up burst. -->
      <transport_descriptor>
        <transport_id>firl_udp_network</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- `local` uses UDP on 127.0.0.1 only since session 7: on these machines Fast DDS's
         shared-memory transport cost twice the CPU of loopback UDP per round (25 agents: 52.9
         rounds/s with shared memory + UDP, 105.2 with UDP alone; a training 6.61 s an episode
         against 5.25 s, same episodes; bench/README.md). `local-shm` below is the former
         default, shared memory + UDP on 127.0.0.1 (`dds.profile: local-shm`). -->
    <!-- Every profile: mutation_tries 1000 (Fast DDS's default 100). A participant takes the first
         free unicast port from its participant id's on, and tries this many: with the default, the
         101st participant of a host and domain found none, knew no one and was known by no one
         (N = 200: 99 agents stayed alone for 240 s; Fast-DDS#6359, #6383). -->
    <participant profile_name="local" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>firl_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <mutation_tries>1000</mutation_tries>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="local-shm">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>firl_shm</transport_id>
          <transport_id>firl_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <mutation_tries>1000</mutation_tries>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="local-udp">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>firl_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <mutation_tries>1000</mutation_tries>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="network">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>firl_udp_network</transport_id>
        </userTransports>
        <builtin>
          <mutation_tries>1000</mutation_tries>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- the server locator comes from the config's dds.server (address:port) -->
    <participant profile_name="discovery-server">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>firl_udp_network</transport_id>
        </userTransports>
        <builtin>
          <mutation_tries>1000</mutation_tries>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Round traffic: perceptions and decisions best-effort, volatile. The coordinator repairs
         a lost perception or decision: it sends the perception again to each agent whose decision
         has not come (after twice the time a round takes without loss, then at doubling
         intervals), and the agent answers a copy of a round it has decided with the same decision
         (agent/resend_schedule.hpp). Reliable decisions cost the agents' reliable writers'
         bookkeeping and an acknowledgement datagram each: 25 agents ran 171-181 rounds/s with both
         reliable, 188-197 with only perceptions so, and 225-227 best-effort both (session 17,
         bench/HISTORY.md). Perceptions go over the transports (UDP), not data-sharing
         (dds::Delivery::kTransport in code): best-effort by data-sharing, at N = 200 through the
         server one agent stopped receiving its perceptions mid-episode in 2 of 2 runs (its reader
         matched; every later round then held it; session 17). Reliable by data-sharing, each
         perception cost two acknowledgement datagrams. Best-effort over UDP: 100 agents 30.1 / 30.2
         rounds/s against 26.7 / 28.3, 25 agents 249.6 / 252.7 against 245.3 / 238.7 (session 18).
         Exports and decisions are bounded, unkeyed types (idl/firl.idl), so between
         processes of one host Fast DDS can deliver them by data-sharing (its default, AUTO).
         Since session 24 neither goes so, decisions too over the transports (in code): after
         a coordinator was killed mid-round, an agent's data-sharing decision writer failed
         nearly every later write, to the next coordinator too (1 run in 4 to 12 of a restart
         test under load; none in 16 over UDP). Exports go over the transports (dds::Delivery::kTransport in code):
         with a reader per neighbour (topics) that was faster since session 17, with one reader
         (partitions) since rounds run on the receive thread (session 22: 25 agents 308.7-337.2
         against 251.4-263.9 rounds/s), and with `local` the receive thread then takes an agent's
         exports and perceptions in the order they were sent (barring loss), which
         deterministic training needs
         (agent/agent_node.cpp, make_export_writer). By data-sharing the
         writer's samples sit in a pool in shared memory (/dev/shm/fast_datasharing_*) that its
         readers map, and a write notifies them instead of sending one UDP datagram to each.
         A writer's pool holds its history (max_samples) plus extra_samples, and is reused as a
         ring: a data-sharing reader that has not taken a sample before the writer has written a
         pool's worth after it loses it, reliable or not (Fast DDS 2.9; a burst of 50 samples
         reached a reader as the last 12 with a pool of 12, the writes all accepted). Round
         traffic is one sample per writer and round, so a pool of 32 holds 32 rounds of lag
         (tests/integration/dds_probe.cpp sends a burst of 30). Readers hear one writer per agent
         on one instance: their history is deep enough for every agent's samples of a few rounds.
         Decisions went so from session 17 to 23 (best-effort: 25 agents 253 against 235
         rounds/s over UDP then; 320.1 / 350.5 steady over UDP in session 24, against 334.2 /
         363.6 by data-sharing). Reliable and over data-sharing, two N = 100 runs had slowed to ~2 rounds/s in their
         second episode (session 10, bench/HISTORY.md).
         Readers on other hosts, the recorder's readers and every endpoint under DDS-Security
         (data-sharing off in code) get the same samples over the transports. -->
    <data_writer profile_name="firl/perception">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>4</max_samples><max_instances>1</max_instances><max_samples_per_instance>4</max_samples_per_instance><extra_samples>28</extra_samples></resourceLimitsQos></topic>
    </data_writer>
    <data_reader profile_name="firl/perception">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4096</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>1</max_instances><max_samples_per_instance>16384</max_samples_per_instance></resourceLimitsQos></topic>
    </data_reader>
    <!-- Exports: each agent writes in a partition of its own, and readers move between partitions
         as the radio's reach changes (dds.scope_by topic: on a topic of its own, firl/export/<id>,
         with a reader per agent in reach; the profile is this one, named after the base topic). Best-effort: on long runs a reliable export stream meets a
         Fast DDS 2.9 defect (a writer stops counting one reader's acknowledgements and sends it
         ever longer GAPs; bench/README.md). The agent re-sends its export until its next round
         instead (agent/resend_schedule.hpp), which also reaches a reader that matched
         late. Transient-local keep-last 1: such a reader is also handed the newest at the match. -->
    <data_writer profile_name="firl/export">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>1</max_samples><max_instances>1</max_instances><max_samples_per_instance>1</max_samples_per_instance><extra_samples>16</extra_samples></resourceLimitsQos></topic>
    </data_writer>
    <data_reader profile_name="firl/export">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4096</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>1</max_instances><max_samples_per_instance>16384</max_samples_per_instance></resourceLimitsQos></topic>
    </data_reader>
    <data_writer profile_name="firl/decision">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>4</max_samples><max_instances>1</max_instances><max_samples_per_instance>4</max_samples_per_instance><extra_samples>28</extra_samples></resourceLimitsQos></topic>
    </data_writer>
    <data_reader profile_name="firl/decision">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4096</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>1</max_instances><max_samples_per_instance>16384</max_samples_per_instance></resourceLimitsQos></topic>
    </data_reader>

    <!-- Graph steps must all reach the learner: reliable, a deep queue for free-running mode. -->
    <data_writer profile_name="firl/graph_step">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="firl/graph_step">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
    </data_reader>

    <!-- Weights: reliable, transient-local, keep-last 1: a late or restarted agent gets the newest. -->
    <data_writer profile_name="firl/weights">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="firl/weights">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>

    <!-- Control: reliable, transient-local, so a late joiner sees the current episode. -->
    <data_writer profile_name="firl/control">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="firl/control">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_reader>

    <!-- Status / heartbeat: reliable, keep-last 1 per (role, id). -->
    <data_writer profile_name="firl/status">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>4096</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
    </data_writer>
    <data_reader profile_name="firl/status">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>4096</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
    </data_reader>
  </profiles>
</dds>
