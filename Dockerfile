# syntax=docker/dockerfile:1
# The vte image: vte-server (the default command), vte-client and vte-trainer
# on Debian bookworm, with the served model bundles (models/), the SAC level
# policies (artifacts/level-policies/), the configs (configs/) and the server
# config; not the baselines or the training milestones (.dockerignore).
#   docker build -t vte:0.1.0 .
#   docker run --rm -p 8500:8500 -p 8501:8501 vte:0.1.0
# deploy/README.md has docker-compose and Kubernetes.

# Build: the same scripts as CI (.ci/run -> scripts/install-deps.sh,
# scripts/build.sh), restricted to the three programs.
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/
RUN ./scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY CMakeLists.txt ./
COPY cmake/ cmake/
COPY proto/ proto/
COPY vte/ vte/
COPY trainer/ trainer/
COPY server/ server/
COPY client/ client/
COPY tests/ tests/
COPY bench/ bench/
COPY scripts/ scripts/
RUN --mount=type=cache,target=/root/.cache/ccache \
    BUILD_DIR=/src/build VTE_BUILD_TARGETS="vte-trainer vte-server vte-client" \
    ./scripts/build.sh \
 && mkdir -p /out \
 && for p in trainer/vte-trainer server/vte-server client/vte-client; do \
      objcopy --strip-debug "build/$p" "/out/$(basename "$p")"; \
    done

# Runtime: only the shared libraries the programs load. The package list
# lives in deploy/runtime-packages.txt, which tests/deploy checks against
# `ldd` of the built programs.
FROM debian:bookworm-slim AS runtime
COPY deploy/runtime-packages.txt /tmp/runtime-packages.txt
RUN export DEBIAN_FRONTEND=noninteractive \
 && apt-get update \
 && sed 's/#.*//' /tmp/runtime-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && groupadd --system --gid 10001 vte \
 && useradd --system --uid 10001 --gid vte --home-dir /opt/vte --no-create-home vte
COPY --from=build /out/ /usr/local/bin/
WORKDIR /opt/vte
COPY configs/ configs/
COPY deploy/server.pbtxt deploy/server.pbtxt
COPY models/ models/
COPY artifacts/level-policies/ artifacts/level-policies/
USER 10001:10001
# gRPC and Prometheus /metrics (listen_address, metrics_address of
# deploy/server.pbtxt)
EXPOSE 8500 8501
# loading and warming up the bundles happens before the port opens
HEALTHCHECK --interval=10s --timeout=6s --start-period=60s --retries=3 \
  CMD ["vte-client", "health", "--server", "localhost:8500", "--timeout", "5"]
# SIGTERM drains (deploy/server.pbtxt: 2 s notice, 10 s grace)
STOPSIGNAL SIGTERM
CMD ["vte-server", "--config", "deploy/server.pbtxt"]
