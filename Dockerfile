# PointCull server image. Build stage = the same install script and build as CI; runtime stage =
# runtime libraries only, a non-root user, and a gRPC health check.
#   docker build -t pointcull-server:0.2.0 .
#   docker run -p 50051:50051 -p 9464:9464 pointcull-server
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh --build && rm -rf /var/lib/apt/lists/*
COPY . .
RUN POINTCULL_BUILD_DIR=/build scripts/build.sh -DPOINTCULL_BUILD_TESTS=OFF \
 && cmake --install /build --prefix /opt/pointcull --component server

FROM debian:bookworm AS runtime
# The release, as CMakeLists.txt's project() says it (docker build --build-arg VERSION=...; tag the
# image with the same: pointcull-server:0.2.0).
ARG VERSION=0.2.0
LABEL org.opencontainers.image.title="pointcull-server" \
      org.opencontainers.image.description="PointCull classifier: point cloud culling for robot vision under communication constraints" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.licenses="Apache-2.0"
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
COPY --from=build /opt/pointcull /opt/pointcull
RUN echo /opt/pointcull/lib > /etc/ld.so.conf.d/pointcull.conf && ldconfig \
 && useradd --system --uid 10001 --home-dir /nonexistent --shell /usr/sbin/nologin pointcull
USER pointcull
ENV POINTCULL_LISTEN=0.0.0.0:50051 \
    POINTCULL_METRICS_LISTEN=0.0.0.0:9464
EXPOSE 50051 9464
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/opt/pointcull/bin/pointcull-health", "--target", "127.0.0.1:50051"]
STOPSIGNAL SIGTERM
# tini as PID 1: it forwards SIGTERM to the server and reaps orphans. Should the decoder launcher
# die, its helpers are re-parented to PID 1, and the server (which waits only for its own children)
# would leave them as zombies filling the pids limit.
ENTRYPOINT ["/usr/bin/tini", "--", "/opt/pointcull/bin/pointcull-server"]
