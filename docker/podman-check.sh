#!/usr/bin/env bash
# Builds the image with buildah from a host-built binary (no Docker daemon, no registry needed),
# runs it with podman, and checks /healthz and one frame round trip.
# Needs: apt-get install -y buildah podman runc mmdebstrap; a release build (cargo build --release).
# The binary is taken from $DIKSLAM_BIN, else $CARGO_TARGET_DIR/release/dikslam, else
# target/release/dikslam, and copied to target/release/dikslam (the prebuilt stage's source).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${DIKSLAM_BIN:-${CARGO_TARGET_DIR:-target}/release/dikslam}
mkdir -p target/release
[ "$BIN" -ef target/release/dikslam ] || cp "$BIN" target/release/dikslam
STORE=(--storage-driver vfs)
if ! podman "${STORE[@]}" image exists localhost/debian-local:bookworm; then
    tmp=$(mktemp -d)
    mmdebstrap --variant=minbase --include=ca-certificates bookworm "$tmp/base.tar"
    podman "${STORE[@]}" import "$tmp/base.tar" localhost/debian-local:bookworm
fi
# --format docker keeps the HEALTHCHECK (the OCI image format has no field for it).
buildah bud --isolation chroot "${STORE[@]}" --format docker --build-arg BASE=localhost/debian-local:bookworm \
    --target prebuilt -t dikslam -f docker/Dockerfile .
podman "${STORE[@]}" rm -f dikslam-check >/dev/null 2>&1 || true
podman "${STORE[@]}" --runtime runc run -d --name dikslam-check \
    --ulimit nofile=1024:1024 --ulimit nproc=4096:4096 -p 127.0.0.1:18080:8080 dikslam
trap 'podman "${STORE[@]}" rm -f dikslam-check >/dev/null' EXIT
for _ in $(seq 30); do curl -fsS http://127.0.0.1:18080/healthz && break; sleep 1; done
echo
id=$(curl -fsS -H 'content-type: application/json' -d '{"name":"container-check"}' \
    http://127.0.0.1:18080/v1/sessions | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
ack=$(curl -fsS -F 'meta={"stamp": 1.0, "odometry": {"x": 0, "y": 0, "theta": 0}};type=application/json' \
    "http://127.0.0.1:18080/v1/sessions/$id/frames")
echo "$ack" | python3 -c 'import json,sys; a=json.load(sys.stdin); assert a["seq"] == 0 and "pose" in a, a; print("frame acknowledged: seq", a["seq"], "status", a["status"], "pose", a["pose"])'
podman "${STORE[@]}" --runtime runc healthcheck run dikslam-check && echo "image healthcheck passed"
podman "${STORE[@]}" exec dikslam-check id
start=$(date +%s)
podman "${STORE[@]}" stop -t 10 dikslam-check >/dev/null
echo "stopped by SIGTERM in $(( $(date +%s) - start )) s, exit code $(podman "${STORE[@]}" inspect -f '{{.State.ExitCode}}' dikslam-check)"
echo "container check passed"
