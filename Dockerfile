# The study platform: `steakhouse serve` on 0.0.0.0:8000. The database comes from
# STEAKHOUSE_DATABASE_URL (docker-compose.yml points it at PostgreSQL); without it, SQLite in
# /data. Migrations run at startup.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    STEAKHOUSE_DATA_DIR=/data

WORKDIR /app
# Dependencies first (a layer that survives source edits), then the source.
COPY pyproject.toml README.md setup.py ./
COPY backend/steakhouse/__init__.py backend/steakhouse/__init__.py
RUN pip install --upgrade pip && pip install -e . && rm -rf backend/steakhouse
COPY backend backend
COPY layouts layouts
COPY studies studies
COPY migrations migrations
COPY frontend frontend
COPY alembic.ini ./
# gcc only for mypyc's compile of the planner's hot modules (setup.py; without it the package
# installs as pure Python), removed again in the same layer.
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev \
    && pip install --no-deps -e . \
    && apt-get purge -y gcc libc6-dev && apt-get autoremove -y && rm -rf /var/lib/apt/lists/* build \
    && useradd --system --uid 10001 steakhouse \
    && mkdir -p /data && chown steakhouse /data
USER steakhouse
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=3s --start-period=20s --retries=5 \
    CMD python -c "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status != 200)"
CMD ["steakhouse", "serve", "--host", "0.0.0.0", "--port", "8000"]
