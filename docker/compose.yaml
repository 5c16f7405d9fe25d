# A containerised swarm: coordinator, learner and N agents on one network, DDS over UDP on the
# containers' eth0 (multicast discovery on the compose network; nothing on the host's interfaces).
#   docker build -f docker/Dockerfile --target full  -t firl:full  .
#   docker build -f docker/Dockerfile --target agent -t firl:agent .
#   docker compose -f docker/compose.yaml up --scale agent=25
# The run folder (metrics, checkpoints, policy) is the `runs` volume.
x-env: &env
  FIRL_DOMAIN: "7"
services:
  learner:
    image: firl:full
    entrypoint: ["firl-learner", "--config", "/config/swarm.yaml", "--out", "/runs/train"]
    environment: { <<: *env, OPENBLAS_NUM_THREADS: "2" }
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
    deploy: { replicas: 25 }
    restart: on-failure
networks:
  swarm: {}
volumes:
  runs: {}
