# firl images (Debian 12, the same apt packages as scripts/install_deps.sh).
#   docker build -f docker/Dockerfile --target full  -t firl:full  .   # coordinator, learner, firl
#   docker build -f docker/Dockerfile --target agent -t firl:agent .   # agent-only runtime (no libtorch)
# Both stages read the base image from BASE, so an offline base (debootstrap + import) works too.
ARG BASE=debian:bookworm-slim

FROM ${BASE} AS build
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install_deps.sh /src/scripts/install_deps.sh
RUN /src/scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
# The full build, and a separate agent-only build without libtorch for the small image.
RUN cmake -S . -B /build/full -G Ninja -DCMAKE_BUILD_TYPE=Release -DFIRL_BUILD_TESTS=OFF -DFIRL_BUILD_BENCH=OFF \
      -DCMAKE_INSTALL_PREFIX=/opt/firl \
 && cmake --build /build/full -j"$(nproc)" && cmake --install /build/full \
 && cmake -S . -B /build/agent -G Ninja -DCMAKE_BUILD_TYPE=Release -DFIRL_WITH_TORCH=OFF -DFIRL_BUILD_TESTS=OFF \
      -DFIRL_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX=/opt/firl-agent \
 && cmake --build /build/agent -j"$(nproc)" --target firl-agent && cmake --install /build/agent --component Unspecified

# Everything: coordinator, learner, firl (and the agent).
FROM ${BASE} AS full
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install_deps.sh /tmp/install_deps.sh
RUN /tmp/install_deps.sh && rm -rf /var/lib/apt/lists/* /tmp/install_deps.sh
COPY --from=build /opt/firl /opt/firl
ENV PATH=/opt/firl/bin:$PATH
WORKDIR /work
ENTRYPOINT ["firl"]

# The agent alone: Fast DDS, yaml-cpp and the agent binary; no libtorch, no world model.
FROM ${BASE} AS agent
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q && apt-get install -y -q --no-install-recommends libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 libstdc++6 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/firl-agent /opt/firl
ENV PATH=/opt/firl/bin:$PATH
ENTRYPOINT ["firl-agent"]
CMD ["--id", "auto", "--config", "/opt/firl/share/firl/launch/firl.yaml"]
