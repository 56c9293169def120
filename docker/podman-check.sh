#!/usr/bin/env bash
# Builds the image with buildah from a host-built binary (no Docker daemon, no registry needed),
# runs it with podman, and checks /healthz and one frame round trip.
# Needs: apt-get install -y buildah podman runc mmdebstrap; a release build (cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/.."
STORE=(--storage-driver vfs)
if ! podman "${STORE[@]}" image exists localhost/debian-local:bookworm; then
    tmp=$(mktemp -d)
    mmdebstrap --variant=minbase --include=ca-certificates bookworm "$tmp/base.tar"
    podman "${STORE[@]}" import "$tmp/base.tar" localhost/debian-local:bookworm
fi
buildah bud --isolation chroot "${STORE[@]}" --build-arg BASE=localhost/debian-local:bookworm \
    --target prebuilt -t dikslam -f docker/Dockerfile .
podman "${STORE[@]}" rm -f dikslam-check >/dev/null 2>&1 || true
podman "${STORE[@]}" --runtime runc run -d --name dikslam-check \
    --ulimit nofile=1024:1024 --ulimit nproc=4096:4096 -p 127.0.0.1:18080:8080 dikslam
trap 'podman "${STORE[@]}" rm -f dikslam-check >/dev/null' EXIT
for _ in $(seq 30); do curl -fsS http://127.0.0.1:18080/healthz && break; sleep 1; done
echo
id=$(curl -fsS -H 'content-type: application/json' -d '{"name":"container-check"}' \
    http://127.0.0.1:18080/v1/sessions | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
curl -fsS -F 'meta={"stamp": 1.0, "odometry": {"x": 0, "y": 0, "theta": 0}};type=application/json' \
    "http://127.0.0.1:18080/v1/sessions/$id/frames"
echo
echo "container check passed"
