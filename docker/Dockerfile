# firl images (Debian 12). Build from the repository root:
#   docker build -f docker/Dockerfile --target full  -t firl:full  .   # coordinator, learner, firl (and the agent)
#   docker build -f docker/Dockerfile --target agent -t firl:agent .   # agent-only runtime (no libtorch)
# `--target agent` never installs libtorch nor compiles the learner: it builds the agent-only tree
# (FIRL_WITH_TORCH=OFF), the same build as docs/deploy.md describes for devices.
# Both targets read the base image from BASE, so an offline base works too, e.g. one made with
# `debootstrap --variant=minbase bookworm DIR MIRROR` and `tar -C DIR -c . | docker import - firl-base`:
#   docker build -f docker/Dockerfile --build-arg BASE=firl-base --target agent -t firl:agent .
# The runtime stages install only the packages that provide the libraries the installed
# executables link (docker/runtime-packages.sh, run in the build stage).
ARG BASE=debian:bookworm-slim

# --- build dependencies: the PKGS of scripts/install_deps.sh without the test-only packages
# (docker/build-packages.sh); the agent-only tree's list also without libtorch
FROM ${BASE} AS deps-agent
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install_deps.sh docker/build-packages.sh /tmp/deps/
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends $(sh /tmp/deps/build-packages.sh /tmp/deps/install_deps.sh --no-torch) \
 && rm -rf /var/lib/apt/lists/*

FROM deps-agent AS deps
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends $(sh /tmp/deps/build-packages.sh /tmp/deps/install_deps.sh) \
 && rm -rf /var/lib/apt/lists/*

# --- the full build (tests and benchmarks off), installed into /opt/firl
FROM deps AS build
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFIRL_BUILD_TESTS=OFF -DFIRL_BUILD_BENCH=OFF \
      -DCMAKE_INSTALL_PREFIX=/opt/firl \
 && cmake --build /build -j"$(nproc)" \
 && cmake --install /build \
 && sh /src/docker/runtime-packages.sh /opt/firl/bin/* > /opt/firl/share/firl/runtime-packages.txt

# --- the agent-only build (FIRL_WITH_TORCH=OFF). `cmake --install` installs every target of the
# tree (there are no install components), so the whole tree is built; the runtime stage then
# copies only bin/firl-agent and share/firl out of it.
FROM deps-agent AS build-agent
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFIRL_WITH_TORCH=OFF -DFIRL_BUILD_TESTS=OFF \
      -DFIRL_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX=/opt/firl \
 && cmake --build /build -j"$(nproc)" \
 && cmake --install /build \
 && sh /src/docker/runtime-packages.sh /opt/firl/bin/firl-agent > /opt/firl/share/firl/runtime-packages.txt

# --- everything: coordinator, learner, firl, the agent. `firl plot` calls gnuplot; `firl launch`
# cleans shared memory with `fastdds shm clean`; fast-discovery-server is for the
# discovery-server profile.
FROM ${BASE} AS full
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /opt/firl /opt/firl
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends $(cat /opt/firl/share/firl/runtime-packages.txt) \
      libopenblas0-pthread fastdds-tools gnuplot-nox procps \
 && rm -rf /var/lib/apt/lists/* \
 && ! ldd /opt/firl/bin/* | grep "not found"
COPY docker/swarm.yaml /etc/firl/swarm.yaml
# libtorch and OpenBLAS both start thread pools: set OPENBLAS_NUM_THREADS per deployment (compose.yaml)
ENV PATH=/opt/firl/bin:$PATH
WORKDIR /work
ENTRYPOINT ["firl"]
CMD ["--help"]

# --- the agent alone: Fast DDS, yaml-cpp and firl-agent; no libtorch, no world model.
# The DDS profiles are at /opt/firl/share/firl/firl_profiles.xml (found next to the binary);
# /etc/firl/swarm.yaml is the container config (`network` profile on eth0).
FROM ${BASE} AS agent
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build-agent /opt/firl/bin/firl-agent /opt/firl/bin/firl-agent
COPY --from=build-agent /opt/firl/share/firl /opt/firl/share/firl
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends $(cat /opt/firl/share/firl/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* \
 && ! ldd /opt/firl/bin/firl-agent | grep "not found"
COPY docker/swarm.yaml /etc/firl/swarm.yaml
ENV PATH=/opt/firl/bin:$PATH
ENTRYPOINT ["firl-agent"]
CMD ["--id", "auto", "--config", "/etc/firl/swarm.yaml"]
