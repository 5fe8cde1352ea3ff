"""Live view: a run served to Foxglove over its WebSocket protocol while it runs.

:class:`LiveServer` starts Foxglove's own WebSocket server (the ``foxglove-sdk`` package,
the optional extra ``live``: ``pip install 'whipple-rig[live]'``) on 127.0.0.1 and
publishes every message :class:`sim.mcaplog.LogWriter` writes, with the same topics,
schemas and payloads as the log (``/sim/state``, ``/linear/eigenvalues``, ``/tf`` and the
scene topics of :mod:`sim.foxglove`). Open it in Foxglove with *Open connection* →
*Foxglove WebSocket* → ``ws://127.0.0.1:PORT``, and the layout
``docs/foxglove_layout.json``.

A live client sees only what is sent after it connects, so the messages that a log
holds once (the bodies, the ghost, the eigenvalues) and the cumulative contact path are
sent again with every block (every 0.5 s of simulated time), stamped with the block's
time: a viewer that connects late, or reconnects, draws the whole bicycle within one
block. With ``pace`` (the CLI's default) the records are sent at the pace of the
simulated time (a 5 s run takes 5 s), in time order across topics; without it, as soon
as each block is computed.

Use :func:`serving` around a run: every :class:`~sim.mcaplog.LogWriter` opened inside
it (``whipple simulate``, either engine) publishes to the server too.
"""

from __future__ import annotations

import contextvars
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
    """The live view cannot start (``foxglove-sdk`` missing, or the port is taken)."""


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

    #: Topics re-sent with every block (a late client sees them within one block).
    LATCHED = ("/bicycle", "/linear/ghost", "/contact_path", "/linear/eigenvalues")

    def __init__(self, port: int = DEFAULT_PORT, *, pace: bool = True, name: str = "whipple-rig"):
        if not (isinstance(port, int) and 0 <= port <= 65535):
            raise InputError(f"--live: port must be 0 to 65535, got {port!r}")
        try:
            import foxglove
        except ImportError:
            raise LiveUnavailable(
                "the live view needs foxglove-sdk: pip install 'whipple-rig[live]'"
            ) from None
        self._fox = foxglove
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name=name, host="127.0.0.1", port=port, context=self._context
            )
        except Exception as exc:  # the SDK raises its own error for a taken port
            raise LiveUnavailable(f"--live: cannot serve on 127.0.0.1:{port}: {exc}") from None
        self.port = int(self._server.port)
        self.pace = bool(pace)
        self._channels: dict[str, object] = {}
        self._pending: list[tuple[int, int, str, bytes]] = []
        self._latched: dict[str, bytes] = {}
        self._clock: tuple[float, int] | None = None  # (wall s, log ns) of the first record
        self.sent = 0

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> None:
        """Advertise ``topic`` (JSON messages of the JSON schema ``schema_name``)."""
        if topic in self._channels:
            return
        self._channels[topic] = self._fox.Channel(
            topic,
            schema=self._fox.Schema(name=schema_name, encoding="jsonschema", data=schema),
            message_encoding="json",
            context=self._context,
        )

    def publish(self, topic: str, log_times: np.ndarray, payloads: Sequence[bytes]) -> None:
        """Queue messages of one topic (sent, in time order, by :meth:`flush`)."""
        n = len(self._pending)
        self._pending.extend(
            (int(t), n + i, topic, p)
            for i, (t, p) in enumerate(zip(log_times, payloads, strict=True))
        )
        if topic in self.LATCHED and len(payloads):
            self._latched[topic] = payloads[-1]

    def flush(self) -> None:
        """Send the queued messages (one block): the latched topics first, then the rest
        in log-time order, paced to the simulated time when :attr:`pace` is set."""
        pending = sorted(self._pending)
        self._pending = []
        if not pending:
            return
        first = pending[0][0]
        fresh = {topic for _, _, topic, _ in pending}
        for topic, payload in self._latched.items():
            if topic not in fresh:
                self._send(topic, payload, first)
        if self._clock is None:
            self._clock = (time.monotonic(), first)
        wall0, log0 = self._clock
        for t_ns, _, topic, payload in pending:
            if self.pace:
                wait = wall0 + (t_ns - log0) * 1e-9 - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            self._send(topic, payload, t_ns)

    def _send(self, topic: str, payload: bytes, t_ns: int) -> None:
        self._channels[topic].log(payload, log_time=int(t_ns))
        self.sent += 1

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
    """Every :class:`~sim.mcaplog.LogWriter` opened inside publishes to ``server``."""
    token = _CURRENT.set(server)
    try:
        yield server
    finally:
        _CURRENT.reset(token)
