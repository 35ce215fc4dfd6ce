# trilab service image. Build from the repository root (the build context is the crate):
#
#   docker build -f docker/Dockerfile -t trilab .
#
# Stage 1 compiles the release binary with the official Rust image and the committed
# Cargo.lock; stage 2 is a slim Debian runtime that holds only the binary and runs it as an
# unprivileged user. See docs/docker.md.

FROM docker.io/library/rust:1.95-bookworm AS builder

WORKDIR /src

# The release profile keeps line tables (file:line in backtraces, most of the binary's size);
# `--build-arg CARGO_PROFILE_RELEASE_STRIP=debuginfo` drops them for a smaller image.
ARG CARGO_PROFILE_RELEASE_STRIP

# Dependencies first, in a layer of their own that is reused until Cargo.toml or Cargo.lock
# change: build them against stub sources. The manifest's explicit [[bin]]/[[bench]]/[[test]]/
# [[example]] tables are dropped (benches/, tests/ and examples/ are not in the image; the
# binary src/main.rs is found without its table); dependencies, features, lints and profiles
# stay as they are, and this manifest is also the one the crate is built with below.
COPY Cargo.toml Cargo.lock ./
RUN awk '/^\[\[(bin|bench|test|example)\]\]/ { skip = 1; next } /^\[/ { skip = 0 } !skip' \
        Cargo.toml > Cargo.deps.toml \
    && mv Cargo.deps.toml Cargo.toml \
    && mkdir src \
    && echo 'fn main() {}' > src/main.rs \
    && touch src/lib.rs \
    && cargo build --release --locked \
    && rm -rf src

# The crate itself, with the files that src/ includes at compile time: the bundled datasets
# (include_str!) and the PostgreSQL migrations (sqlx::migrate!).
# COPY keeps the sources' own (older) modification times, so touch the crate roots to make
# cargo rebuild them instead of keeping the stub binary.
COPY data ./data
COPY migrations ./migrations
COPY src ./src
RUN touch src/main.rs src/lib.rs \
    && cargo build --release --locked --bin trilab \
    && install -D -m 0755 target/release/trilab /out/trilab \
    && /out/trilab --version

FROM docker.io/library/debian:bookworm-slim AS runtime

LABEL org.opencontainers.image.title="trilab" \
      org.opencontainers.image.description="Multi-view triangulation and calibrated SfM evaluation as an HTTP/JSON service" \
      org.opencontainers.image.licenses="MIT OR Apache-2.0"

# A fixed, unprivileged uid/gid (10001) so that bind-mounted data directories can be
# chowned to it on the host; /data is created here so a new named volume inherits its owner.
RUN groupadd --system --gid 10001 trilab \
    && useradd --system --uid 10001 --gid trilab --home-dir /data --no-create-home \
        --shell /usr/sbin/nologin trilab \
    && mkdir /data \
    && chown trilab:trilab /data

COPY --from=builder /out/trilab /usr/local/bin/trilab

ENV TRILAB_BIND=0.0.0.0:8080 \
    TRILAB_DATA_DIR=/data \
    RUST_LOG=info

USER 10001:10001
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8080

# No curl in the image: the binary checks itself (GET /health on the loopback interface).
HEALTHCHECK --interval=30s --timeout=5s --start-period=15s --retries=3 \
    CMD ["trilab", "healthcheck"]

ENTRYPOINT ["trilab"]
CMD ["serve"]
