# trilab with Docker Compose (docs/docker.md). From the repository root:
#
#   docker compose -f docker/compose.yaml up -d --build
#
# Settings come from the shell or from docker/.env (next to this file):
#   TRILAB_API_TOKEN   bearer token required on POST and DELETE; unset = no token
#   TRILAB_PUBLISH     host address:port of the API (default 127.0.0.1:8080, loopback only;
#                      8080 or 0.0.0.0:8080 to serve the network)
#   TRILAB_IMAGE       image to run or build (default trilab:latest)
#   RUST_LOG           log filter (default info)
name: trilab

# Settings shared by every trilab service (one now; the replicas of the "replicas" profile
# reuse them later).
x-trilab: &trilab
  image: ${TRILAB_IMAGE:-trilab:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  restart: unless-stopped
  environment:
    RUST_LOG: ${RUST_LOG:-info}
    # Without a value: passed through from the shell or .env when set, absent otherwise.
    TRILAB_API_TOKEN:
  healthcheck:
    test: ["CMD", "trilab", "healthcheck"]
    interval: 30s
    timeout: 5s
    start_period: 15s
    retries: 3
  # SIGTERM lets running requests finish and queued jobs be recorded before the stop.
  stop_grace_period: 30s
  # The service writes only to /data.
  read_only: true
  tmpfs:
    - /tmp
  cap_drop:
    - ALL
  security_opt:
    - no-new-privileges:true

services:
  trilab:
    <<: *trilab
    ports:
      - "${TRILAB_PUBLISH:-127.0.0.1:8080}:8080"
    volumes:
      - trilab-data:/data

volumes:
  # Jobs and results; survives `docker compose down` and image upgrades (not `down -v`).
  trilab-data:
