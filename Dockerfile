# Multi-stage build: compile with the Rust toolchain, run on a minimal image.
# scripts/check-container assembles the runtime stage's layout from this
# file (its COPY, ENV, USER, ENTRYPOINT and HEALTHCHECK) and runs it in a
# chroot, without an engine.
#
# Both base images are pinned by digest, so a rebuild uses the reviewed
# bytes. To update one, read the tag's current digest and replace it here:
#   docker buildx imagetools inspect rust:1.95-slim-bookworm
#   docker buildx imagetools inspect gcr.io/distroless/cc-debian12:nonroot
# (or `crane digest <image>`), then run `bash scripts/test`.
FROM rust:1.95-slim-bookworm@sha256:d7482085ff5b415f84dba5647ae71606650bdef00db7aeb69f4b3d170c3e4082 AS build
WORKDIR /src
# OpenBLAS's LAPACK for the dense symmetric eigenproblems (loaded at run
# time; the service falls back to faer without it): the library and the
# two it needs that distroless lacks, gathered in /opt/lapack
COPY scripts/gather-lapack /usr/local/bin/gather-lapack
RUN apt-get update \
    && apt-get install -y --no-install-recommends libopenblas0-pthread \
    && rm -rf /var/lib/apt/lists/* \
    && gather-lapack /opt/lapack
# dependencies first, so that source edits do not rebuild them
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs && touch src/lib.rs \
    && for b in $(sed -n '/^\[\[bench\]\]/{n;s/^name = "\(.*\)"$/\1/p;}' Cargo.toml); do \
        echo 'fn main() {}' > benches/$b.rs; done \
    && cargo build --release --locked \
    && rm -rf src benches
COPY src ./src
COPY static ./static
COPY examples ./examples
COPY benches ./benches
RUN touch src/main.rs src/lib.rs && cargo build --release --locked

# distroless: glibc and CA certificates only, no shell; runs as uid 65532
FROM gcr.io/distroless/cc-debian12:nonroot@sha256:9dac0a79194e45a7da0158a9c6da57b217585af0786db3845d1f0ec1a0dd182f
COPY --from=build /src/target/release/vibration-service /usr/local/bin/vibration-service
COPY --from=build /opt/lapack /opt/lapack
ENV VIBRATION_BIND=0.0.0.0:8080 \
    VIBRATION_LOG_FORMAT=json \
    VIBRATION_LAPACK=/opt/lapack/libopenblas.so.0 \
    LD_LIBRARY_PATH=/opt/lapack
EXPOSE 8080
USER nonroot
# the binary's own probe: no curl or shell needed in the image
HEALTHCHECK --interval=10s --timeout=3s --start-period=2s --retries=3 \
    CMD ["/usr/local/bin/vibration-service", "healthcheck"]
ENTRYPOINT ["/usr/local/bin/vibration-service"]
