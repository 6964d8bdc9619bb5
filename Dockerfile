# Multi-stage build: compile with the Rust toolchain, run on a minimal image.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# OpenBLAS's LAPACK for the dense symmetric eigenproblems (loaded at run
# time; the service falls back to faer without it): the library and the
# two it needs that distroless lacks, gathered in /opt/lapack
RUN apt-get update \
    && apt-get install -y --no-install-recommends libopenblas0-pthread \
    && rm -rf /var/lib/apt/lists/* \
    && mkdir /opt/lapack \
    && ob="$(ldconfig -p | awk '/libopenblas\.so\.0 /{print $NF; exit}')" \
    && cp -L "$ob" /opt/lapack/libopenblas.so.0 \
    && for lib in $(ldd "$ob" | awk '/gfortran|quadmath/ {print $3}'); do cp -L "$lib" /opt/lapack/; done
# dependencies first, so that source edits do not rebuild them
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs && touch src/lib.rs \
    && for b in sdof mdof load; do echo 'fn main() {}' > benches/$b.rs; done \
    && cargo build --release --locked \
    && rm -rf src benches
COPY src ./src
COPY static ./static
COPY benches ./benches
RUN touch src/main.rs src/lib.rs && cargo build --release --locked

# distroless: glibc and CA certificates only, no shell; runs as uid 65532
FROM gcr.io/distroless/cc-debian12:nonroot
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
