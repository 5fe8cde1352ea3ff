"""Live view: ``whipple simulate --live`` serves the log's topics over Foxglove's WebSocket
protocol on 127.0.0.1, checked with a protocol client of each subprotocol
(``foxglove.websocket.v1`` of Foxglove Studio 1.x, ``foxglove.sdk.v1`` of the current
app)."""

from __future__ import annotations

import asyncio
import json
import struct
import threading
from pathlib import Path

import pytest

websockets = pytest.importorskip("websockets")

from whipple.sim import foxglove as fx  # noqa: E402
from whipple.sim.mcaplog import EIGEN_TOPIC, STATE_TOPIC, TF_TOPIC, read_log  # noqa: E402


async def _client(
    url: str, protocol: str, ready: threading.Event, done: threading.Event, got: dict
) -> None:
    """Subscribe to every channel advertised; collect (log time, payload) per topic."""
    async with websockets.connect(url, subprotocols=[protocol], open_timeout=10) as ws:
        got["protocol"] = ws.subprotocol
        topics: dict[int, str] = {}
        subs: dict[int, str] = {}
        got["server"] = json.loads(await ws.recv())
        ready.set()
        loop = asyncio.get_running_loop()
        idle_since = None
        new: list[dict] = []  # advertised, not yet subscribed
        while True:
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=0.1)
            except websockets.ConnectionClosed:
                return  # the server stopped
            except TimeoutError:
                if new:  # subscribe once the advertisements pause, as a viewer does
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                    new = []
                if done.is_set():
                    if idle_since is None:
                        idle_since = loop.time()
                    elif loop.time() - idle_since > 1.0:
                        return
                continue
            if isinstance(msg, str):
                op = json.loads(msg)
                if op.get("op") == "advertise":
                    for ch in op["channels"]:
                        topics[ch["id"]] = ch["topic"]
                        got.setdefault("channels", {})[ch["topic"]] = ch
                        sid = len(subs) + 1
                        subs[sid] = ch["topic"]
                        new.append({"id": sid, "channelId": ch["id"]})
                continue
            if msg[0] == 0x01:  # message data: opcode, subscription id, log time, payload
                sid, t_ns = struct.unpack_from("<IQ", msg, 1)
                got.setdefault("messages", {}).setdefault(subs[sid], []).append(
                    (t_ns, bytes(msg[13:]))
                )


@pytest.mark.parametrize("protocol", ["foxglove.websocket.v1", "foxglove.sdk.v1"])
def test_simulate_live_serves_the_log_topics(tmp_path: Path, protocol: str) -> None:
    from whipple.cli import main
    from whipple.sim.live import LiveServer, serving

    out = tmp_path / "live.mcap"
    server = LiveServer(0, pace=True)
    got: dict = {}
    ready, done = threading.Event(), threading.Event()
    thread = threading.Thread(
        target=lambda: asyncio.run(_client(server.url, protocol, ready, done, got)), daemon=True
    )
    thread.start()
    assert ready.wait(10), "no serverInfo from the live server"
    try:
        with server, serving(server):
            rc = main(["simulate", "--speed", "4", "--duration", "1.5", "--out", str(out),
                       "--record-rate", "50"])  # fmt: skip
    finally:
        done.set()
        thread.join(15)
    assert rc == 0
    assert got["server"]["op"] == "serverInfo" and got["protocol"] == protocol
    log = read_log(out)
    want = {STATE_TOPIC, EIGEN_TOPIC, TF_TOPIC, *fx.SCENE_TOPICS}
    assert set(got["channels"]) == set(log.topics) == want
    for topic, ch in got["channels"].items():
        assert ch["encoding"] == "json" and ch["schemaEncoding"] == "jsonschema", topic
    assert got["channels"][TF_TOPIC]["schemaName"] == "foxglove.FrameTransforms"
    msgs = got["messages"]
    # every record of the run arrived live, the same payloads as the log's, in time order
    from mcap.reader import make_reader

    with open(out, "rb") as f:
        logged = {}
        for _, ch, m in make_reader(f).iter_messages():
            logged.setdefault(ch.topic, []).append((m.log_time, m.data))
    for topic in (STATE_TOPIC, TF_TOPIC, fx.PATH_TAIL_TOPIC):
        # all from the client's subscription on (it may miss the very first records)
        assert len(msgs[topic]) >= 0.8 * len(logged[topic]), topic
        assert msgs[topic] == logged[topic][-len(msgs[topic]) :], topic
    # the bodies and ghost: the log's one message (a late subscriber gets it at once)
    for topic in (fx.BODIES_TOPIC, fx.GHOST_TOPIC):
        assert {p for _, p in msgs[topic]} == {p for _, p in logged[topic]}
    times = [t for t, _ in msgs[TF_TOPIC]]
    assert times == sorted(times) and times[-1] == logged[TF_TOPIC][-1][0]


def test_late_subscriber_gets_the_bodies_at_once(tmp_path: Path) -> None:
    """A client that connects after the bodies were sent still draws the whole bicycle."""
    from whipple.linear.parameters import load
    from whipple.sim.live import LiveServer, serving
    from whipple.sim.mcaplog import record
    from whipple.sim.state import Perturbation

    with LiveServer(0, pace=False) as server:
        with serving(server):
            record(tmp_path / "a.mcap", load("benchmark"), 4.0, 0.6, Perturbation.kick(0.5),
                   profile="fast", record_rate=50.0)  # fmt: skip
        got: dict = {}
        ready, done = threading.Event(), threading.Event()
        done.set()
        asyncio.run(_client(server.url, "foxglove.websocket.v1", ready, done, got))
    msgs = got["messages"]
    assert set(msgs) == {fx.BODIES_TOPIC, fx.GHOST_TOPIC, fx.PATH_TOPIC, EIGEN_TOPIC}
    bodies = json.loads(msgs[fx.BODIES_TOPIC][0][1])
    assert {e["id"] for e in bodies["entities"]} == set(fx.FRAMES)


def test_live_port_errors() -> None:
    from whipple.errors import InputError
    from whipple.sim.live import LiveServer, LiveUnavailable

    with pytest.raises(InputError, match="port"):
        LiveServer(70000)
    with LiveServer(0) as a, pytest.raises(LiveUnavailable, match=str(a.port)):
        LiveServer(a.port)
