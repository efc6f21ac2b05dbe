"""A TCP proxy on loopback that holds back everything the server sends by a fixed delay: a slow
connection, for the browser check's round-trip test (HTTP and websockets alike).

    with slow_proxy("127.0.0.1", 8000, delay_s=0.3) as proxy:
        page.goto(f"{proxy.base_url}/study/x")        # every reply arrives 300 ms late

Bytes keep their order; the client-to-server direction is not delayed, so a round trip takes
the delay plus what it took before. The proxy runs its own asyncio loop in a thread.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass(frozen=True)
class SlowProxy:
    host: str
    port: int

    @property
    def base_url(self) -> str:
        return f"http://{self.host}:{self.port}"


async def _forward(reader: asyncio.StreamReader, writer: asyncio.StreamWriter, delay_s: float) -> None:
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[tuple[float, bytes]] = asyncio.Queue()

    async def deliver() -> None:
        while True:
            due, chunk = await queue.get()
            if not chunk:
                break
            await asyncio.sleep(max(0.0, due - loop.time()))
            writer.write(chunk)
            await writer.drain()

    sender = asyncio.create_task(deliver())
    try:
        while chunk := await reader.read(65536):
            queue.put_nowait((loop.time() + delay_s, chunk))
    finally:
        queue.put_nowait((loop.time() + delay_s, b""))
        with contextlib.suppress(ConnectionError):
            await sender
        writer.close()


async def _pipe(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    try:
        while chunk := await reader.read(65536):
            writer.write(chunk)
            await writer.drain()
    finally:
        writer.close()


@contextmanager
def slow_proxy(upstream_host: str, upstream_port: int, *, delay_s: float) -> Iterator[SlowProxy]:
    loop = asyncio.new_event_loop()
    started = threading.Event()
    holder: dict[str, object] = {}

    async def handle(client_r: asyncio.StreamReader, client_w: asyncio.StreamWriter) -> None:
        try:
            server_r, server_w = await asyncio.open_connection(upstream_host, upstream_port)
        except OSError:
            client_w.close()
            return
        with contextlib.suppress(ConnectionError):
            await asyncio.gather(_pipe(client_r, server_w), _forward(server_r, client_w, delay_s))

    async def main() -> None:
        server = await asyncio.start_server(handle, "127.0.0.1", 0)
        holder["server"] = server
        holder["port"] = server.sockets[0].getsockname()[1]
        started.set()
        async with server:
            await server.serve_forever()

    def run() -> None:
        asyncio.set_event_loop(loop)
        with contextlib.suppress(asyncio.CancelledError):
            loop.run_until_complete(main())
        # Let the cancelled connections finish closing before the loop goes.
        loop.run_until_complete(asyncio.gather(*asyncio.all_tasks(loop), return_exceptions=True))

    thread = threading.Thread(target=run, name="slow-proxy", daemon=True)
    thread.start()
    if not started.wait(10):
        raise RuntimeError("the slow proxy did not start")

    async def shutdown() -> None:
        # Every task: the server's serve_forever and each open connection's pumps.
        for task in asyncio.all_tasks():
            if task is not asyncio.current_task():
                task.cancel()

    try:
        yield SlowProxy("127.0.0.1", int(holder["port"]))  # type: ignore[arg-type]
    finally:
        asyncio.run_coroutine_threadsafe(shutdown(), loop).result(10)
        thread.join(10)
        loop.close()
