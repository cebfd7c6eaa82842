"""``--view``: the recorder's streams served to Foxglove over its WebSocket protocol (reasonnav.live)."""

from __future__ import annotations

import json
import struct
import tempfile
from pathlib import Path

import pytest
from websockets.sync.client import connect

from reasonnav.errors import is_user_error
from reasonnav.live import LiveView, LiveViewError
from reasonnav.record import TOPICS, msgdef, serialize, string_msg, typestore


def _recv_json(ws: object, op: str) -> dict:
    for _ in range(50):
        msg = ws.recv(timeout=10)  # type: ignore[attr-defined]
        if isinstance(msg, str):
            data = json.loads(msg)
            if data.get("op") == op:
                return data
    raise AssertionError(f"no {op} message")


def test_a_foxglove_client_subscribes_and_gets_cdr_messages() -> None:
    view = LiveView(port=0)
    try:
        for topic in ("/speech", "/decisions"):
            view.add_topic(topic, TOPICS[topic], msgdef(TOPICS[topic]))
        assert view.url.startswith("ws://127.0.0.1:") and view.port > 0
        with connect(view.url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            info = _recv_json(ws, "serverInfo")
            assert "time" in info.get("capabilities", [])
            adv = _recv_json(ws, "advertise")
            chans = {c["topic"]: c for c in adv["channels"]}
            assert chans["/speech"]["encoding"] == "cdr" and chans["/speech"]["schemaEncoding"] == "ros2msg"
            assert chans["/speech"]["schemaName"] == "std_msgs/msg/String"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": chans["/speech"]["id"]}]}))
            payload = serialize(string_msg("robot: Do you know where Room 3027 is?"), "std_msgs/msg/String")
            got = None
            for i in range(100):  # the subscription reaches the server asynchronously: resend until data arrives
                view.write("/speech", 1_500_000_000 + i, payload)
                view.write("/decisions", 1_500_000_000 + i, serialize(string_msg("{}"), "std_msgs/msg/String"))
                try:
                    while got is None:  # drain what came: JSON ops, time (0x02), message data (0x01)
                        msg = ws.recv(timeout=0.2)
                        if isinstance(msg, bytes) and msg[0] == 0x01:
                            got = msg
                except TimeoutError:
                    pass
                if got is not None:
                    break
            assert got is not None, "no message data arrived"
            sub_id, stamp = struct.unpack_from("<IQ", got, 1)
            assert sub_id == 7 and stamp >= 1_500_000_000  # only the subscribed channel
            text = typestore().deserialize_cdr(got[13:], "std_msgs/msg/String").data
            assert text == "robot: Do you know where Room 3027 is?"
    finally:
        view.close()


def test_a_busy_port_or_a_public_address_is_a_user_error() -> None:
    view = LiveView(port=0)
    try:
        with pytest.raises(LiveViewError, match="in use") as err:
            LiveView(port=view.port)
        assert is_user_error(err.value)
    finally:
        view.close()
    with pytest.raises(LiveViewError, match="loopback"):
        LiveView(port=0, host="0.0.0.0")


def test_run_episode_with_view_serves_every_topic_while_it_drives() -> None:
    """`reasonnav run --view`: a client connected during a (short) episode gets the recorder's topics."""
    import socket
    import threading
    import time

    from reasonnav.episode import EpisodeConfig, run_episode

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    seen: dict[str, object] = {"topics": set(), "odom": 0}

    def client() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=2)
            except OSError:
                time.sleep(0.05)
                continue
            with ws:
                adv = _recv_json(ws, "advertise")
                chans = {c["topic"]: c["id"] for c in adv["channels"]}
                seen["topics"] = set(chans)
                ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": chans["/odom"]}]}))
                try:
                    while True:
                        msg = ws.recv(timeout=5)
                        if isinstance(msg, bytes) and msg[0] == 0x01:
                            seen["odom"] = int(seen["odom"]) + 1  # type: ignore[call-overload]
                except Exception:  # the server stopped at the episode's end
                    return

    th = threading.Thread(target=client, daemon=True)
    th.start()
    res = run_episode(EpisodeConfig(world="hospital", goal="3027", time_limit=8.0, view_port=port, progress=False,
                                    out_dir=Path(tempfile.mkdtemp()) / "ep"))
    th.join(timeout=30)
    assert not res.success and res.recording["bag"] is None
    assert seen["topics"] == set(TOPICS)
    assert int(seen["odom"]) > 0  # type: ignore[call-overload]
