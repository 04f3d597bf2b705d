# syntax=docker/dockerfile:1
#
# The workers' image: the release `xtask` on PATH and the workspace's
# configurations in /opt/pursuit/configs. Build and push it from the
# workspace root (BuildKit, the default builder of current Docker):
#
#     docker build -t IMAGE .
#     docker push IMAGE
#
# then give IMAGE to the Kubernetes manifests (`pursuit_cluster::k8s::Spec::image`).
# The pods run as user 10001 (`k8s::RUN_AS`); the run folder on the shared
# claim must be writable by it.

FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY . .
# Only xtask: the workspace's Python binding (crates/python) is a pyo3 cdylib
# that needs a Python to link. The cache mounts keep the registry and the
# build between image builds; the binary is copied out of the cached target
# folder in the same step.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked -p xtask \
    && cp target/release/xtask /usr/local/bin/xtask

FROM debian:bookworm-slim
# A numeric user, so that Kubernetes can check `runAsNonRoot`.
RUN groupadd --gid 10001 pursuit \
    && useradd --uid 10001 --gid 10001 --create-home --shell /usr/sbin/nologin pursuit
COPY --from=build /usr/local/bin/xtask /usr/local/bin/xtask
COPY configs /opt/pursuit/configs
USER 10001:10001
WORKDIR /home/pursuit
ENTRYPOINT ["xtask"]
CMD ["--help"]
