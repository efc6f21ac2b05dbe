# Several instances on one PostgreSQL behind HAProxy (README: "Several instances").
#   docker compose -f deploy/docker-compose.cluster.yml up --build
# then open http://localhost:8080/ . The app image is the repository's Dockerfile-less install:
# python:3.11-slim with the package installed from the source tree (see `app.build`).
# Scale with `--scale app=N` and raise the `server-template app 3` count in haproxy.cfg to match.
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: steakhouse
      POSTGRES_PASSWORD: steakhouse
      POSTGRES_DB: steakhouse
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "steakhouse"]
      interval: 2s
      retries: 30

  app:
    image: python:3.11-slim
    working_dir: /src
    volumes:
      - ..:/src:ro
    # Installs into the container (not the read-only source) and serves on 8000. Each replica
    # names itself after its container (hostname), so its leases survive its own restarts.
    # Port 8000 is published only on this compose network, where the proxy is the one client,
    # so its X-Forwarded-For is believed ('*'); the proxy sets it from the real peer.
    command: >
      sh -c "pip install --quiet --no-cache-dir --target /opt/app /src &&
             PYTHONPATH=/opt/app python -m steakhouse.cli.main serve
             --host 0.0.0.0 --port 8000 --instance-id $$(hostname)
             --data-dir /tmp/data --forwarded-allow-ips '*'"
    environment:
      STEAKHOUSE_DATABASE_URL: postgresql+psycopg://steakhouse:steakhouse@db:5432/steakhouse
      STEAKHOUSE_ADMIN_TOKEN: ${STEAKHOUSE_ADMIN_TOKEN:?set an admin token}
      STEAKHOUSE_STUDIES_DIR: /src/studies
      STEAKHOUSE_LAYOUTS_DIR: /src/layouts
      STEAKHOUSE_FRONTEND_DIR: /src/frontend
      STEAKHOUSE_MIGRATIONS_DIR: /src/migrations
    depends_on:
      db:
        condition: service_healthy
    deploy:
      replicas: 3
    stop_grace_period: 15s

  proxy:
    image: haproxy:2.6
    volumes:
      - ./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro
    environment:
      STEAKHOUSE_PROXY_BIND: ":8080"
    ports:
      - "8080:8080"
    depends_on:
      - app

volumes:
  pgdata:
