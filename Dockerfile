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
# GPU nodes: the runtime-cuda target, built only when asked for (BuildKit, the
# default builder since Docker 23, skips stages the target does not need):
#   docker build --target runtime-cuda --build-context libtorch=/opt/libtorch \
#     --build-arg CUDA_PACKAGE_VERSION=12-4 -t mgserve:0.1.0-cuda .
# The libtorch context is an unpacked C++11-ABI CUDA LibTorch (pytorch.org's
# archive, or torch/ inside a CUDA PyTorch wheel); CUDA_PACKAGE_VERSION names
# its CUDA release in NVIDIA's Debian 12 repository, whose toolkit the build
# needs to configure against it. The host needs the NVIDIA driver and the
# NVIDIA Container Toolkit (docker run --gpus all; Kubernetes: the NVIDIA
# device plugin, deploy/kubernetes/gpu). docs/deploy.md has the rest.

ARG BASE_IMAGE=debian:bookworm

# The Debian toolchain and the sources, shared by both builds.
FROM ${BASE_IMAGE} AS toolchain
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

FROM toolchain AS build
RUN --mount=type=cache,target=/root/.cache/ccache \
    set -eux; \
    cmake -S /src -B /src/build -G Ninja -DCMAKE_BUILD_TYPE=Release; \
    cmake --build /src/build --target mgserver mgclient; \
    deploy/docker/runtime-packages.sh build/server/mgserver build/client/mgclient \
      > /tmp/mgserve/runtime-packages.list; \
    cat /tmp/mgserve/runtime-packages.list

# CUDA build: the same sources against the CUDA LibTorch of the libtorch
# build context, with NVIDIA's toolkit (nvcc, CUDA headers and libraries) that
# its CMake package configures against.
FROM toolchain AS build-cuda
ARG DEBIAN_FRONTEND=noninteractive
ARG CUDA_PACKAGE_VERSION=12-4
ARG CUDA_REPOSITORY=https://developer.download.nvidia.com/compute/cuda/repos/debian12/x86_64
COPY --from=libtorch / /opt/libtorch
RUN set -eux; \
    apt-get update; \
    apt-get install -y --no-install-recommends ca-certificates curl; \
    curl -fsSL -o /tmp/cuda-keyring.deb "${CUDA_REPOSITORY}/cuda-keyring_1.1-1_all.deb"; \
    dpkg -i /tmp/cuda-keyring.deb; \
    apt-get update; \
    apt-get install -y --no-install-recommends "cuda-toolkit-${CUDA_PACKAGE_VERSION}"; \
    rm -rf /var/lib/apt/lists/* /tmp/cuda-keyring.deb
RUN --mount=type=cache,target=/root/.cache/ccache \
    set -eux; \
    cmake -S /src -B /src/build-cuda -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH=/opt/libtorch \
      -DCMAKE_CUDA_COMPILER=/usr/local/cuda/bin/nvcc; \
    cmake --build /src/build-cuda --target mgserver mgclient; \
    MG_COPIED_LIBRARY_DIRS=/opt/libtorch/lib \
      deploy/docker/runtime-packages.sh build-cuda/server/mgserver \
      build-cuda/client/mgclient > /tmp/mgserve/runtime-packages.list

# What both runtime images share: the user, the folders, ports, health check
# and entry point.
FROM ${BASE_IMAGE} AS runtime-base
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

# The GPU image: LibTorch's own libraries (CUDA runtime, cuBLAS, cuDNN) are
# copied; the driver comes from the host through the container toolkit.
FROM runtime-base AS runtime-cuda
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=build-cuda /tmp/mgserve/runtime-packages.list /tmp/mgserve/runtime-packages.list
RUN set -eux; \
    apt-get update; \
    xargs -a /tmp/mgserve/runtime-packages.list \
      apt-get install -y --no-install-recommends; \
    rm -rf /var/lib/apt/lists/* /tmp/mgserve
COPY --from=build-cuda /opt/libtorch/lib /opt/libtorch/lib
COPY --from=build-cuda /src/build-cuda/server/mgserver /src/build-cuda/client/mgclient /usr/local/bin/
ENV LD_LIBRARY_PATH=/opt/libtorch/lib \
    NVIDIA_VISIBLE_DEVICES=all \
    NVIDIA_DRIVER_CAPABILITIES=compute,utility \
    MG_DEVICE=cuda
USER 10001:10001

# The default image (last stage): Debian's CPU LibTorch.
FROM runtime-base AS runtime
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=build /tmp/mgserve/runtime-packages.list /tmp/mgserve/runtime-packages.list
RUN set -eux; \
    apt-get update; \
    xargs -a /tmp/mgserve/runtime-packages.list \
      apt-get install -y --no-install-recommends; \
    rm -rf /var/lib/apt/lists/* /tmp/mgserve
COPY --from=build /src/build/server/mgserver /src/build/client/mgclient /usr/local/bin/
USER 10001:10001
