# syntax=docker/dockerfile:1
# mgserve container image: the mgserver gRPC service plus mgclient (used by the
# health check). Built and run by users elsewhere (no Docker engine runs on the
# development machines; tests/deploy checks this file statically):
#   docker build -t mgserve:latest .
#   docker run -p 50051:50051 -p 9464:9464 -v mgserve-data:/data \
#     -v "$PWD/models:/models:ro" mgserve:latest
# See docs/deploy.md for Kubernetes and the compose stack.
#
# Packages. The build stage installs exactly scripts/packages.txt (the list
# scripts/setup installs; comments and blank lines stripped with the same
# expression). The runtime stage installs only the runtime subset of it:
# deploy/docker/runtime-packages.sh lists the packages that own every shared
# library the built binaries load (ldd), pinned to the versions installed in
# the build stage, so every runtime package is one the build stage got from
# packages.txt (directly or as a dependency) and nothing else is added.
#
# GPU nodes (CUDA LibTorch). Debian's libtorch-dev is CPU-only. For a CUDA
# image, replace libtorch-dev in the build stage with the C++11-ABI CUDA
# LibTorch archive from pytorch.org (or the one inside a CUDA PyTorch wheel),
# unpacked at /opt/libtorch, configure with -DCMAKE_PREFIX_PATH=/opt/libtorch,
# run runtime-packages.sh with MG_COPIED_LIBRARY_DIRS=/opt/libtorch/lib (it
# then skips LibTorch's own libraries), and copy /opt/libtorch/lib into the
# runtime stage with /opt/libtorch/lib on LD_LIBRARY_PATH. The host needs the
# NVIDIA driver and the NVIDIA Container Toolkit (docker run --gpus all;
# Kubernetes: the NVIDIA device plugin and a nvidia.com/gpu limit). LibTorch bundles its own protobuf; if it clashes with
# Debian's gRPC/protobuf, build only the engine and mgbench with
# -DMG_ENGINE_ONLY=ON. This variant is not built or tested here.

ARG BASE_IMAGE=debian:bookworm

FROM ${BASE_IMAGE} AS build
ARG DEBIAN_FRONTEND=noninteractive
COPY scripts/packages.txt /tmp/mgserve/packages.txt
RUN set -eux; \
    grep -v -E '^\s*(#|$)' /tmp/mgserve/packages.txt > /tmp/mgserve/packages.list; \
    apt-get update; \
    xargs -a /tmp/mgserve/packages.list \
      apt-get install -y --no-install-recommends; \
    rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN --mount=type=cache,target=/root/.cache/ccache \
    set -eux; \
    cmake -S /src -B /src/build -G Ninja -DCMAKE_BUILD_TYPE=Release; \
    cmake --build /src/build --target mgserver mgclient; \
    deploy/docker/runtime-packages.sh build/server/mgserver build/client/mgclient \
      > /tmp/mgserve/runtime-packages.list; \
    cat /tmp/mgserve/runtime-packages.list

FROM ${BASE_IMAGE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=build /tmp/mgserve/runtime-packages.list /tmp/mgserve/runtime-packages.list
RUN set -eux; \
    apt-get update; \
    xargs -a /tmp/mgserve/runtime-packages.list \
      apt-get install -y --no-install-recommends; \
    rm -rf /var/lib/apt/lists/* /tmp/mgserve
COPY --from=build /src/build/server/mgserver /src/build/client/mgclient /usr/local/bin/

# A fixed numeric uid so Kubernetes' runAsNonRoot can verify it and volume
# ownership (fsGroup) matches.
RUN set -eux; \
    groupadd --system --gid 10001 mgserve; \
    useradd --system --uid 10001 --gid 10001 --home-dir /data --no-create-home \
      --shell /usr/sbin/nologin mgserve; \
    install -d -o mgserve -g mgserve -m 0750 /data; \
    install -d -o mgserve -g mgserve -m 0755 /models
# Created and owned before VOLUME so fresh named volumes inherit the ownership.
VOLUME ["/data", "/models"]
USER 10001:10001
WORKDIR /data

# gRPC API and the HTTP port with /metrics, /healthz and /readyz.
EXPOSE 50051 9464

# grpc.health.v1 through the real client; exit 0 only when SERVING.
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD ["mgclient", "--server", "127.0.0.1:50051", "health"]

# Everything else (workers, limits, tokens, TLS) comes from --config FILE,
# MG_* environment variables or extra arguments appended to these.
ENTRYPOINT ["mgserver", "--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9464", "--data", "/data", "--model", "/models"]
CMD []
