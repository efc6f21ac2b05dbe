"""`steakhouse serve`: the study platform on uvicorn (SQLite in ./data unless told otherwise).

Before listening it migrates the database (`alembic upgrade head`), loads `studies/` and
`layouts/`, and sets up the admin token; a bad study or layout file is reported, one problem a
line, and the command exits 1.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "serve",
        help="run the study platform (web server)",
        description=(
            "Run the study platform: migrate the database, load the study configs and layouts, print "
            "the admin token at first start, then serve participants and the dashboard."
        ),
    )
    parser.add_argument("--host", default=None, help="interface to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=None, help="port (default 8000; 0 = any free)")
    parser.add_argument(
        "--database-url",
        default=None,
        help="SQLAlchemy URL, e.g. postgresql+psycopg://user@host/db "
        "(default: STEAKHOUSE_DATABASE_URL, else SQLite at <data dir>/steakhouse.db)",
    )
    parser.add_argument("--data-dir", type=Path, default=None, help="data folder (default ./data)")
    parser.add_argument(
        "--studies-dir", type=Path, default=None, help="study configs to load instead of the shipped ones"
    )
    parser.add_argument(
        "--layouts-dir", type=Path, default=None, help="a folder of your own layouts, added to the shipped ones"
    )
    parser.add_argument(
        "--instance-id",
        default=None,
        help="this instance's name when several share one PostgreSQL (default host:port); "
        "unique per running instance, and kept across its restarts",
    )
    parser.add_argument("--tick-hz", type=float, default=None, help="override every study's tick rate")
    parser.add_argument(
        "--forwarded-allow-ips",
        default=None,
        help="addresses of the proxies whose X-Forwarded-For/-Proto headers are believed (comma-separated, "
        "networks allowed, '*' any); default none: the client is the TCP peer (STEAKHOUSE_FORWARDED_ALLOW_IPS)",
    )
    parser.add_argument(
        "--log-level", default="info", choices=["debug", "info", "warning"], help="server log detail (default info)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import uvicorn
    from pydantic import ValidationError

    from steakhouse.domain.layout import LayoutError
    from steakhouse.server.instance import InstanceConflict, claim_sqlite
    from steakhouse.server.main import create_app
    from steakhouse.server.settings import Settings
    from steakhouse.server.state import prepare
    from steakhouse.study.errors import StudyError

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    overrides = {
        "host": args.host,
        "port": args.port,
        "database_url": args.database_url,
        "data_dir": args.data_dir,
        "studies_dir": args.studies_dir,
        "layouts_dir": args.layouts_dir,
        "tick_hz": args.tick_hz,
        "instance_id": args.instance_id,
        "forwarded_allow_ips": args.forwarded_allow_ips,
    }
    try:
        settings = Settings(**{k: v for k, v in overrides.items() if v is not None})
    except ValidationError as exc:
        for err in exc.errors():
            print(f"steakhouse serve: {'.'.join(map(str, err['loc']))}: {err['msg']}", file=sys.stderr)
        return 2
    try:
        instance_lock = claim_sqlite(settings.resolved_database_url)  # held until the process ends
    except InstanceConflict as exc:
        print(f"steakhouse serve: {exc}", file=sys.stderr)
        return 1
    try:
        state = prepare(settings)
    except (StudyError, LayoutError) as exc:
        print("steakhouse serve: cannot start, invalid configuration:", file=sys.stderr)
        for problem in exc.problems:
            print(f"  {problem}", file=sys.stderr)
        return 1
    app = create_app(settings, state=state)
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level=args.log_level,
        # The app's own logging config stays; uvicorn adds its access log.
        log_config=None,
        timeout_graceful_shutdown=5,
        # The client address (rate limits, logs) is the TCP peer's unless it is a configured
        # proxy, which deploy/haproxy.cfg makes set X-Forwarded-For from its own peer.
        proxy_headers=bool(settings.forwarded_allow_ips),
        forwarded_allow_ips=settings.forwarded_allow_ips or None,
        # h11 (not httptools, which has no limit) so that a request line + headers over
        # header_limit_bytes is refused (400) instead of buffered: 200 KB of headers were taken.
        # Neither parser times out a slow header: the proxy in front does (README, deploy/).
        http="h11",
        h11_max_incomplete_event_size=settings.header_limit_bytes,
        # Game messages are tiny (the game refuses over 4 KiB with an `error`); a frame above
        # this is not even read into memory: uvicorn closes that socket (1009), the trial pauses.
        ws_max_size=64 * 1024,
        # No permessage-deflate: a frame is under 1 KB (about 4 KB/s a participant at 5 Hz),
        # and compressing every frame of every trial cost the server ~4 % of its CPU.
        ws_per_message_deflate=False,
        # A connection that dies without a close (network gone) is found by the missing pong
        # within ~10 s; the socket then closes and the trial pauses instead of playing on unseen.
        ws_ping_interval=5.0,
        ws_ping_timeout=5.0,
    )
    if instance_lock is not None:
        instance_lock.close()
    return 0
