# syntax=docker/dockerfile:1
# archsimd in a container (docs/docker.md). Build from the repository root:
#   docker build -f docker/Dockerfile -t archsim .          (podman: add --format docker, so
#                                                             the HEALTHCHECK is kept)
# Two stages: `build` compiles and installs on Debian 12 with the -dev packages; the runtime
# image gets the installed programs and only the shared libraries they load, found from the
# binaries themselves (ldd -> dpkg -S), so the list cannot drift from what is linked.

FROM debian:bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config \
      libsundials-dev libopenblas-dev liblapacke-dev libmicrohttpd-dev libjansson-dev \
      libsqlite3-dev nettle-dev \
 && rm -rf /var/lib/apt/lists/*
# Only what the build reads, so that edits elsewhere (docs, tests) keep this stage cached.
COPY CMakeLists.txt /src/
COPY cmake /src/cmake
COPY src /src/src
# ARCHSIM_BUILD: what `archsimd`'s /v1/version reports as build (the context has no .git);
# scripts/docker-smoke.sh passes `git describe`.
ARG ARCHSIM_BUILD=unknown
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
      -DARCHSIM_BUILD_TESTS=OFF -DARCHSIM_BUILD_BENCH=OFF \
      -DARCHSIM_GIT_DESCRIBE="$ARCHSIM_BUILD" \
 && cmake --build /build -j "$(nproc)" \
 && cmake --install /build --prefix /opt/archsim \
 && /opt/archsim/bin/archsim version
# The Debian packages that own the libraries the two programs load.
RUN set -e; mkdir -p /out; \
    for lib in $(ldd /opt/archsim/bin/archsim /opt/archsim/bin/archsimd \
                 | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u); do \
      real=$(readlink -f "$lib"); \
      dpkg -S "$lib" 2>/dev/null || dpkg -S "$real" 2>/dev/null || dpkg -S "${real#/usr}" \
        || { echo "no package owns $lib ($real)" >&2; exit 1; }; \
    done | cut -d: -f1 | sort -u > /out/runtime-packages; \
    cat /out/runtime-packages

FROM debian:bookworm
COPY --from=build /out/runtime-packages /usr/local/share/archsim/runtime-packages
# curl is for the HEALTHCHECK.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      $(cat /usr/local/share/archsim/runtime-packages) curl \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 archsim \
 && useradd --system --uid 10001 --gid archsim --home-dir /var/lib/archsim \
      --shell /usr/sbin/nologin archsim \
 && mkdir -p /var/lib/archsim \
 && chown archsim:archsim /var/lib/archsim
COPY --from=build /opt/archsim/bin/archsim /opt/archsim/bin/archsimd /usr/local/bin/
# One OpenBLAS thread per process: the daemon's parallelism is its --workers.
ENV OPENBLAS_NUM_THREADS=1
USER archsim
WORKDIR /var/lib/archsim
# The database (and its WAL) lives on this volume.
VOLUME ["/var/lib/archsim"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=15s --retries=3 \
  CMD curl -fsS -o /dev/null http://127.0.0.1:8080/v1/health || exit 1
# Listening on every interface of the container (that is what the port mapping reaches), so a
# token is required: mount it as a secret at /run/secrets/archsim_token (compose.yaml does),
# owned by uid 10001 and readable by no group or others (archsimd refuses it otherwise; without
# a token it refuses this listen unless given --insecure-no-token).
# Arguments after the image name replace CMD, e.g. `--workers 4 --token-file /run/secrets/t`.
ENTRYPOINT ["archsimd", "--listen", "0.0.0.0:8080", "--db", "/var/lib/archsim/archsim.db"]
CMD ["--token-file", "/run/secrets/archsim_token"]
