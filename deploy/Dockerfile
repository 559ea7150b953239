# The supervisor and the bundled scenarios, vehicles and controllers, for deploy/kubernetes/.
#   docker build -f deploy/Dockerfile -t <registry>/vdyn-supervisor:<tag> .
# (BuildKit reads deploy/Dockerfile.dockerignore: target/ stays out of the context.)
# The latest stable toolchain (the workspace needs 1.89 or later).
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p supervisor

FROM debian:bookworm-slim
COPY --from=build /src/target/release/supervisor /usr/local/bin/supervisor
# `supervisor results` finds the thesis cases in ./scenarios (their vehicle and controller files
# are relative to them).
WORKDIR /vdyn
COPY scenarios scenarios
COPY vehicles vehicles
COPY controllers controllers
ENTRYPOINT ["supervisor"]
