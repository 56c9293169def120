# dikslam server image. Stages:
#   build     - compiles the release binary (needs a Rust image; the default for Docker users)
#   prebuilt  - copies a binary built on the host (target/release/dikslam), for machines that
#               cannot pull a Rust image:  --target prebuilt
#   runtime   - the default: the binary from `build`
# The base of the runtime stages is ARG BASE (any Debian bookworm image).
ARG BASE=debian:bookworm-slim
ARG RUST_IMAGE=rust:1.85-bookworm

FROM ${RUST_IMAGE} AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin dikslam

FROM ${BASE} AS base
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/dikslam dikslam \
    && mkdir -p /var/lib/dikslam \
    && chown dikslam:dikslam /var/lib/dikslam
# Inside the container the server listens on all interfaces; publish the port on the host's
# loopback only (compose.yaml does), because the API has no authentication.
ENV DIKSLAM_BIND=0.0.0.0:8080 \
    DIKSLAM_DB=/var/lib/dikslam/dikslam.db \
    RUST_LOG=info
VOLUME ["/var/lib/dikslam"]
EXPOSE 8080
USER dikslam
WORKDIR /var/lib/dikslam
# No curl in the image: bash's /dev/tcp asks /healthz.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ' 200 ' <&3"]
ENTRYPOINT ["/usr/local/bin/dikslam"]
CMD ["serve"]

FROM base AS prebuilt
COPY --chown=root:root target/release/dikslam /usr/local/bin/dikslam

FROM base AS runtime
COPY --from=build --chown=root:root /src/target/release/dikslam /usr/local/bin/dikslam
