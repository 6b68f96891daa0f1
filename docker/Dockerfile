# uvms-rmpf image: every service, the tools and the Fast DDS discovery server, one image.
#   docker build -f docker/Dockerfile -t uvms-rmpf .        (from the repository root)
# Debian packages only. The build stage's list is tools/lib/common.sh's less what only the
# tests, benchmarks, plots and CI need (checked by the ctest uvms_docker_lint).

FROM debian:bookworm AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      cmake g++ make pkg-config \
      libfastrtps-dev fastddsgen fastdds-tools \
      libeigen3-dev libspdlog-dev nlohmann-json3-dev libcli11-dev \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /src
# .dockerignore (repository root) keeps build*/, out/ and .git out of the context.
COPY . /src
# The project has no install() rules: the executables are built and copied by name.
# UVMS_QOS_DIR is the services' compiled-in fallback for the QoS file.
ARG UVMS_BINARIES="uvms-plant uvms-reference uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor uvmsctl uvms-launch uvms-sim"
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
      -DBUILD_TESTING=OFF -DUVMS_BUILD_BENCH=OFF -DUVMS_BUILD_DDS=ON \
      -DUVMS_QOS_DIR=/usr/local/share/uvms/config/qos \
 && cmake --build /build -j "$(nproc)" --target ${UVMS_BINARIES} \
 && mkdir -p /stage/bin \
 && for b in ${UVMS_BINARIES}; do install -m 0755 "/build/bin/$b" /stage/bin/; done

FROM debian:bookworm AS runtime
ARG DEBIAN_FRONTEND=noninteractive
# Shared libraries of the executables (ldd-checked by uvms_docker_lint), fastdds-tools for
# `fastdds discovery`, procps for the pgrep healthcheck, openssl for the credentials service.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libfoonathan-memory0.7.2 libtinyxml2-9 libssl3 libsqlite3-0 \
      libspdlog1.10 libfmt9 \
      fastdds-tools procps openssl \
 && rm -rf /var/lib/apt/lists/*

# The volumes' mount points exist and belong to uvms, so Docker creates the named volumes
# (compose.yaml) writable by the services: the CAs' store, one folder per identity for the
# credentials service, and the folder each secured service reads its own from.
RUN groupadd --system uvms \
 && useradd --system --gid uvms --home-dir /var/lib/uvms --shell /usr/sbin/nologin uvms \
 && mkdir -p /var/lib/uvms/out /var/lib/uvms/ca /run/uvms/creds \
 && for id in plant reference disturbance mpc fuzzy supervisor uvmsctl; do mkdir -p /run/uvms/identities/$id; done \
 && chown -R uvms:uvms /var/lib/uvms /run/uvms

COPY --from=build /stage/bin/ /usr/local/bin/
COPY config/ /usr/local/share/uvms/config/
COPY docker/entrypoint.sh /usr/local/bin/uvms-entrypoint
COPY tools/uvmsctl/uvmsctl.bash /usr/share/bash-completion/completions/uvmsctl
COPY tools/security/gen-credentials tools/security/provision-credentials /usr/local/lib/uvms/security/
RUN chmod 0755 /usr/local/bin/uvms-entrypoint /usr/local/lib/uvms/security/*

ENV UVMS_BIN_DIR=/usr/local/bin \
    UVMS_CONFIG_DIR=/usr/local/share/uvms/config \
    UVMS_OUT=/var/lib/uvms/out \
    UVMS_QOS=udp
USER uvms
WORKDIR /var/lib/uvms
VOLUME ["/var/lib/uvms/out"]
# RTPS well-known UDP ports for domain 0 (docs/deploy.md) and the discovery server's.
EXPOSE 7400-7401/udp 7410-7431/udp 11811/udp
ENTRYPOINT ["/usr/local/bin/uvms-entrypoint"]
CMD ["sim"]
