# A containerised swarm: coordinator, learner and N agents on one network, DDS over UDP on the
# containers' eth0 (multicast discovery on the compose network; nothing on the host's interfaces).
#   docker build -f docker/Dockerfile --target full  -t firl:full  .
#   docker build -f docker/Dockerfile --target agent -t firl:agent .
#   docker compose -f docker/compose.yaml up
# N is the config's lattice (swarm.yaml: the case study's 5x5 = 25); the coordinator waits for all
# of them, so change `replicas` (or `--scale agent=N`) together with world.lattice_rows/cols.
# The run folder (metrics, checkpoints, policy) is the `runs` volume.
# DDS in containers (docs/deploy.md): the `network` profile has no shared-memory transport, so
# containers never try /dev/shm of another one; each container has its own address, which makes
# the participants' GUIDs distinct although every process has the same pid; on networks without
# multicast (overlay networks) use the `discovery-server` profile.
x-env: &env
  FIRL_DOMAIN: "7"
services:
  learner:
    image: firl:full
    entrypoint: ["firl-learner", "--config", "/config/swarm.yaml", "--out", "/runs/train"]
    environment: *env
    volumes: ["./swarm.yaml:/config/swarm.yaml:ro", "runs:/runs"]
    networks: [swarm]
  coordinator:
    image: firl:full
    entrypoint: ["firl-coordinator", "--config", "/config/swarm.yaml", "--mode", "train", "--out", "/runs/train"]
    environment: *env
    volumes: ["./swarm.yaml:/config/swarm.yaml:ro", "runs:/runs"]
    networks: [swarm]
    depends_on: [learner]
  agent:
    image: firl:agent
    command: ["--id", "auto", "--config", "/config/swarm.yaml"]
    environment: *env
    volumes: ["./swarm.yaml:/config/swarm.yaml:ro"]
    networks: [swarm]
    depends_on: [coordinator]   # --id auto asks the coordinator for an id (30 s, then exits and restarts)
    deploy: { replicas: 25 }
    restart: on-failure
networks:
  swarm: {}
volumes:
  runs: {}
