# Build: the release binary from the committed lock file.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY benches ./benches
COPY examples ./examples
COPY assets ./assets
RUN cargo build --release --locked --bin uav-planner

# Run: a slim image, a non-root user, the binary and nothing else.
FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --no-create-home planner \
    && mkdir /data && chown planner /data
COPY --from=build /src/target/release/uav-planner /usr/local/bin/uav-planner
USER 10001
ENV UAV_PLANNER_ADDR=0.0.0.0:8080 UAV_PLANNER_DATA_DIR=/data
VOLUME /data
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s CMD ["uav-planner", "healthcheck"]
ENTRYPOINT ["uav-planner"]
CMD ["serve"]
