# The config the compose swarm shares: the case study over the `network` profile on eth0.
dds:
  profile: network
  interfaces: [eth0]
coordinator:
  discovery_timeout_s: 120
