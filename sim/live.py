"""Live view: a run served to Foxglove over its WebSocket protocol while it runs.

:class:`LiveServer` serves Foxglove's WebSocket protocol on 127.0.0.1 and publishes every
message :class:`sim.mcaplog.LogWriter` writes, with the same topics, schemas and payloads
as the log (``/sim/state``, ``/linear/eigenvalues``, ``/tf`` and the scene topics of
:mod:`sim.foxglove`). Open it in Foxglove with *Open connection* → *Foxglove WebSocket* →
``ws://127.0.0.1:PORT``, and the layout ``docs/foxglove_layout.json``.

The server is the small part of the protocol a viewer of a run needs (``serverInfo``,
``advertise``, ``subscribe``, ``unsubscribe``, message data), on the ``websockets``
package (the optional extra ``live``: ``pip install 'whipple-rig[live]'``), speaking
both subprotocols: ``foxglove.websocket.v1`` of Foxglove Studio 1.x and
``foxglove.sdk.v1`` of the current app. (``foxglove-sdk`` 0.30's server speaks only
the second: Studio 1.48 is refused with HTTP 400.)

A live client sees only what is sent after it subscribes, so the messages that a log
holds once (the bodies, the ghost, the eigenvalues) and the cumulative contact path are
sent to each client again when it subscribes to their topic, stamped with the current
time: a viewer that connects late, or a panel added later, draws the whole bicycle at
once. With ``pace`` (the CLI's default) the records are sent at the pace of the
simulated time (a 5 s run takes 5 s), in time order across topics; without it, as soon
as each block is computed.

Use :func:`serving` around a run: every :class:`~sim.mcaplog.LogWriter` opened inside
it (``whipple simulate``, either engine) publishes to the server too.
"""

from __future__ import annotations

import contextvars
import struct
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import numpy as np

from whipple.errors import InputError, RunError

__all__ = ["LiveServer", "LiveUnavailable", "serving", "current", "DEFAULT_PORT"]

#: Foxglove's usual WebSocket port.
DEFAULT_PORT = 8765

_CURRENT: contextvars.ContextVar[LiveServer | None] = contextvars.ContextVar(
    "whipple_live_server", default=None
)


class LiveUnavailable(RunError):
    """The live view cannot start (``websockets`` missing, or the port is taken)."""


class _WebSocketServer:
    """Foxglove's WebSocket protocol, the part a viewer of a run needs, on 127.0.0.1.

    Speaks both subprotocols: ``foxglove.websocket.v1`` (Foxglove Studio 1.x, e.g. the
    1.48 web app) and ``foxglove.sdk.v1`` (the current Foxglove app), whose messages
    used here are the same: ``serverInfo`` and ``advertise`` (JSON text), the client's
    ``subscribe`` / ``unsubscribe``, and message data (binary: opcode 1, subscription id
    uint32, log time uint64 in ns, payload). Runs an asyncio loop of the ``websockets``
    package in a daemon thread; :meth:`log` may be called from any thread.
    """

    SUBPROTOCOLS = ("foxglove.websocket.v1", "foxglove.sdk.v1")

    def __init__(self, port: int, name: str, on_subscribe):
        import asyncio
        import threading

        from websockets.asyncio.server import serve

        self._asyncio = asyncio
        self.name = name
        self._on_subscribe = on_subscribe
        self._channels: dict[int, dict] = {}
        self._clients: dict[object, dict[int, int]] = {}  # connection -> channel -> sub id
        self._loop = asyncio.new_event_loop()
        self._session = str(time.time_ns())
        started = threading.Event()
        failure: list[BaseException] = []

        async def start() -> None:
            self._queue = asyncio.Queue()
            self._pump_task = asyncio.ensure_future(self._pump())
            self._server = await serve(
                self._handle,
                "127.0.0.1",
                port,
                subprotocols=list(self.SUBPROTOCOLS),
                compression=None,
                max_size=2**24,
            )

        def finish() -> None:
            tasks = asyncio.all_tasks(self._loop)
            for task in tasks:
                task.cancel()
            self._loop.run_until_complete(asyncio.gather(*tasks, return_exceptions=True))
            self._loop.close()

        def run() -> None:
            asyncio.set_event_loop(self._loop)
            try:
                self._loop.run_until_complete(start())
            except BaseException as exc:  # the port is taken, ...
                failure.append(exc)
                finish()
                started.set()
                return
            started.set()
            try:
                self._loop.run_forever()
            finally:
                finish()

        self._thread = threading.Thread(target=run, name="whipple-live", daemon=True)
        self._thread.start()
        started.wait()
        if failure:
            self._thread.join()
            raise failure[0]
        self.port = int(next(iter(self._server.sockets)).getsockname()[1])

    async def _handle(self, ws) -> None:
        import json

        subs: dict[int, int] = {}
        await ws.send(json.dumps({"op": "serverInfo", "name": self.name, "capabilities": [],
                                  "supportedEncodings": [], "metadata": {},
                                  "sessionId": self._session}))  # fmt: skip
        self._clients[ws] = subs  # first: a channel added from now on is advertised to it
        if self._channels:
            await ws.send(self._advertise(list(self._channels.values())))
        try:
            async for text in ws:
                if not isinstance(text, str):
                    continue
                try:
                    op = json.loads(text)
                except ValueError:
                    continue
                if op.get("op") == "subscribe":
                    for s in op.get("subscriptions", []):
                        cid = s.get("channelId")
                        if cid in self._channels:
                            subs[cid] = int(s["id"])
                            for t_ns, payload in self._on_subscribe(self._channels[cid]["topic"]):
                                await ws.send(self._frame(subs[cid], t_ns, payload))
                elif op.get("op") == "unsubscribe":
                    gone = set(op.get("subscriptionIds", []))
                    for cid in [c for c, sid in subs.items() if sid in gone]:
                        del subs[cid]
        except Exception:  # a client that goes away
            pass
        finally:
            self._clients.pop(ws, None)

    @staticmethod
    def _advertise(channels: list[dict]) -> str:
        import json

        return json.dumps({"op": "advertise", "channels": channels})

    @staticmethod
    def _frame(sub_id: int, t_ns: int, payload: bytes) -> bytes:
        return _FRAME.pack(1, sub_id, t_ns) + payload

    def _broadcast(self, make) -> None:
        # one queue, one sender: every client gets the messages in the order logged
        self._loop.call_soon_threadsafe(self._queue.put_nowait, make)

    async def _pump(self) -> None:
        while True:
            make = await self._queue.get()
            for ws, subs in list(self._clients.items()):
                data = make(subs)
                if data is not None:
                    try:
                        await ws.send(data)
                    except Exception:  # a client that went away
                        pass

    @property
    def subscriptions(self) -> int:
        """Subscriptions of all connected clients."""
        return sum(len(subs) for subs in list(self._clients.values()))

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        cid = len(self._channels) + 1
        ch = {"id": cid, "topic": topic, "encoding": "json", "schemaName": schema_name,
              "schema": schema.decode(), "schemaEncoding": "jsonschema"}  # fmt: skip
        self._channels[cid] = ch
        text = self._advertise([ch])
        self._broadcast(lambda subs: text)
        return cid

    def log(self, channel: int, payload: bytes, t_ns: int) -> None:
        self._broadcast(
            lambda subs: self._frame(subs[channel], t_ns, payload) if channel in subs else None
        )

    def stop(self) -> None:
        async def close() -> None:
            while not self._queue.empty():  # what was logged goes out first
                await self._asyncio.sleep(0.01)
            await self._asyncio.sleep(0.05)
            self._pump_task.cancel()
            self._server.close()
            await self._server.wait_closed()

        try:
            self._asyncio.run_coroutine_threadsafe(close(), self._loop).result(10)
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)


_FRAME = struct.Struct("<BIQ")


class LiveServer:
    """Foxglove WebSocket server on 127.0.0.1 that republishes a log's messages.

    Parameters
    ----------
    port : int
        TCP port (0: any free one; :attr:`port` says which).
    pace : bool
        Send each record at its simulated time after the first block's start (real
        time); otherwise as soon as its block is written.
    name : str
        Server name shown by the viewer.
    """

    #: Topics whose newest message each new subscriber gets at once.
    LATCHED = ("/bicycle", "/linear/ghost", "/contact_path", "/linear/eigenvalues")

    def __init__(self, port: int = DEFAULT_PORT, *, pace: bool = True, name: str = "whipple-rig"):
        if not (isinstance(port, int) and 0 <= port <= 65535):
            raise InputError(f"--live: port must be 0 to 65535, got {port!r}")
        try:
            import websockets  # noqa: F401
        except ImportError:
            raise LiveUnavailable(
                "the live view needs websockets: pip install 'whipple-rig[live]'"
            ) from None
        try:
            self._server = _WebSocketServer(port, name, self._latched_for)
        except OSError as exc:
            raise LiveUnavailable(f"--live: cannot serve on 127.0.0.1:{port}: {exc}") from None
        self.port = self._server.port
        self.pace = bool(pace)
        self._channels: dict[str, int] = {}
        self._pending: list[tuple[int, int, str, bytes]] = []
        self._latched: dict[str, bytes] = {}
        self._now = 0  # log time of the last message sent (ns)
        self._clock: tuple[float, int] | None = None  # (wall s, log ns) of the first record
        self.sent = 0

    @property
    def subscriptions(self) -> int:
        """Subscriptions of all connected clients (a viewer subscribes to what it shows)."""
        return self._server.subscriptions

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> None:
        """Advertise ``topic`` (JSON messages of the JSON schema ``schema_name``).

        Parameters
        ----------
        topic : str
            The topic, as in the log.
        schema_name : str
            The message schema's name (``foxglove.FrameTransforms``, ...).
        schema : str
            The JSON schema text.
        """
        if topic not in self._channels:
            self._channels[topic] = self._server.add_channel(topic, schema_name, schema)

    def publish(self, topic: str, log_times: np.ndarray, payloads: Sequence[bytes]) -> None:
        """Queue messages of one topic (sent, in time order, by :meth:`flush`).

        Parameters
        ----------
        topic : str
            The topic (added with :meth:`add_channel`).
        payloads : sequence of bytes
            The messages, JSON encoded as in the log.
        log_times : sequence of int
            Log time of each message (ns since the epoch).
        """
        n = len(self._pending)
        self._pending.extend(
            (int(t), n + i, topic, p)
            for i, (t, p) in enumerate(zip(log_times, payloads, strict=True))
        )

    def flush(self) -> None:
        """Send the queued messages (one block) in log-time order, paced to the
        simulated time when :attr:`pace` is set."""
        pending = sorted(self._pending)
        self._pending = []
        if not pending:
            return
        if self._clock is None:
            self._clock = (time.monotonic(), pending[0][0])
        wall0, log0 = self._clock
        for t_ns, _, topic, payload in pending:
            if self.pace:
                wait = wall0 + (t_ns - log0) * 1e-9 - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            if topic in self.LATCHED:
                self._latched[topic] = payload
            self._now = max(self._now, t_ns)
            self._server.log(self._channels[topic], payload, t_ns)
            self.sent += 1

    def _latched_for(self, topic: str) -> list[tuple[int, bytes]]:
        """What a new subscriber to ``topic`` gets at once (called by the server)."""
        payload = self._latched.get(topic)
        return [] if payload is None else [(self._now, payload)]

    def close(self) -> None:
        """Stop the server."""
        self._server.stop()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def current() -> LiveServer | None:
    """The server of the enclosing :func:`serving` block, if any."""
    return _CURRENT.get()


@contextmanager
def serving(server: LiveServer) -> Iterator[LiveServer]:
    """Every :class:`~sim.mcaplog.LogWriter` opened inside publishes to ``server``.

    Parameters
    ----------
    server : LiveServer or None
        The server every log writer in the block publishes to (``None``: none).
    """
    token = _CURRENT.set(server)
    try:
        yield server
    finally:
        _CURRENT.reset(token)
