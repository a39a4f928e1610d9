# archsimd with its database on a named volume and its token as a secret (docs/docker.md).
#   (umask 077; head -c 32 /dev/urandom | base64 > docker/archsim_token)
#   chown 10001:10001 docker/archsim_token      # the container's user; mode stays 0600
#   docker compose -f docker/compose.yaml up -d --build
#   curl -H "Authorization: Bearer $(cat docker/archsim_token)" localhost:8080/v1/version
services:
  archsimd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: archsim:latest
    # Published on the host's loopback only (ARCHSIM_PORT, default 8080): put a TLS proxy in
    # front to serve a network.
    ports:
      - "127.0.0.1:${ARCHSIM_PORT:-8080}:8080"
    volumes:
      - archsim-data:/var/lib/archsim
    # A file secret is bind-mounted with the host file's owner and mode (uid/gid/mode below are
    # for implementations that apply them): owner uid 10001, no group/other access.
    secrets:
      - source: archsim_token
        target: archsim_token
        uid: "10001"
        gid: "10001"
        mode: 0400
    command: ["--workers", "2", "--token-file", "/run/secrets/archsim_token"]
    # SIGTERM puts running jobs back in the queue and closes the database (docs/service.md).
    stop_grace_period: 30s
    restart: unless-stopped

secrets:
  archsim_token:
    file: ./archsim_token

volumes:
  archsim-data:
