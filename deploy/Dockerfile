# chuted (and the chute client) in a container, Debian 12 based. From the
# repository root:
#   docker build -f deploy/Dockerfile -t chute .
#   docker run -d --name chuted -p 50551:50551 -p 127.0.0.1:9464:9464 \
#     -v chuted-data:/var/lib/chuted \
#     -v /srv/chuted/tokens:/etc/chuted/tokens:ro -v /srv/chuted/tls:/etc/chuted/tls:ro chute
# The image's flags are deploy/chuted.flags: the token file and the TLS
# certificate and key (server.pem, server.key) are mounted from the host
# (files readable by the container's user chute). Flags after the image
# name are added to ENTRYPOINT's (later flags win), e.g. `... chute
# --workers 4 --threads-per-job 2`. `docker stop` sends SIGTERM: running
# jobs checkpoint and continue at the next start (give them time: `docker
# stop -t 120`); `docker kill -s HUP chuted` rereads the token file.

# Build stage: the toolchain and -dev packages of deploy/install-deps.sh.
FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN rm -rf build \
 && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release \
 && cmake --build build -j"$(nproc)" --target chuted chute

# Runtime stage: only the shared libraries the two programs link (apt
# brings what those depend on).
FROM debian:12-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libhdf5-103-1 libspdlog1.10 libfmt9 libsqlite3-0 libssl3 zlib1g \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system chute \
 && useradd --system --gid chute --home-dir /var/lib/chuted --no-create-home --shell /usr/sbin/nologin chute \
 && install -d -o chute -g chute -m 750 /var/lib/chuted
COPY --from=build /src/build/server/chuted /usr/local/bin/chuted
COPY --from=build /src/build/client/chute /usr/local/bin/chute
COPY deploy/chuted.flags /etc/chuted/chuted.flags
USER chute
VOLUME /var/lib/chuted
# gRPC (ChuteService, health, reflection) and Prometheus GET /metrics.
EXPOSE 50551 9464
# The flags file first; then what a container needs: listen on every
# interface of the container, data in the volume.
ENTRYPOINT ["/usr/local/bin/chuted", "--config", "/etc/chuted/chuted.flags", "--data-dir", "/var/lib/chuted", \
            "--listen", "0.0.0.0:50551", "--metrics-listen", "0.0.0.0:9464"]
