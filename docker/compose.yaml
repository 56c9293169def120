# docker compose -f docker/compose.yaml up --build   (or podman-compose)
services:
  dikslam:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: dikslam
    # Loopback only: the API has no authentication.
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - dikslam-data:/var/lib/dikslam
    restart: unless-stopped

volumes:
  dikslam-data: {}
