# The platform with PostgreSQL:  docker compose up --build   then open http://localhost:8000
# Set STEAKHOUSE_ADMIN_TOKEN (e.g. in .env) or read the generated one from `docker compose logs app`.
services:
  db:
    image: postgres:16
    environment:
      POSTGRES_USER: steakhouse
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-steakhouse}
      POSTGRES_DB: steakhouse
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U steakhouse -d steakhouse"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  app:
    build: .
    depends_on:
      db:
        condition: service_healthy
    environment:
      STEAKHOUSE_DATABASE_URL: postgresql+psycopg://steakhouse:${POSTGRES_PASSWORD:-steakhouse}@db:5432/steakhouse
      STEAKHOUSE_ADMIN_TOKEN: ${STEAKHOUSE_ADMIN_TOKEN:-}
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status != 200)"]
      interval: 10s
      timeout: 3s
      start_period: 20s
      retries: 5
    restart: unless-stopped

volumes:
  pgdata:
