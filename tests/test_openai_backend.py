"""OpenAIBackend against a real chat-completions server on loopback (http.server in a thread)."""

import base64
import json
import logging
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from reasonnav.perception.landmarks import DOOR, FRONTIER, Landmark, Snapshot
from reasonnav.types import Pose2D
from reasonnav.vlm.base import BackendError
from reasonnav.vlm.cache import ResponseCache
from reasonnav.vlm.openai_backend import OpenAIBackend, parse_label, parse_sign, system_prompt

KEY = "sk-test-SECRET-0123456789"


class FakeServer:
    """Speaks POST /v1/chat/completions; answers from a script (text, or an int HTTP status, or 'sleep')."""

    def __init__(self):
        self.script: list = []
        self.requests: list[dict] = []
        self.headers: list[dict] = []
        self.stopped = False
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                outer.requests.append(body)
                outer.headers.append(dict(self.headers))
                step = outer.script.pop(0) if outer.script else "no script"
                if step == "sleep":
                    time.sleep(0.6)
                    step = "late"
                if isinstance(step, int):
                    self.send_response(step)
                    self.send_header("Content-Type", "application/json")
                    self.end_headers()
                    self.wfile.write(json.dumps({"error": {"message": f"status {step}"}}).encode())
                    return
                data = {
                    "choices": [{"message": {"role": "assistant", "content": step}}],
                    "usage": {"prompt_tokens": 100, "completion_tokens": 10},
                }
                raw = json.dumps(data).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(raw)))
                self.end_headers()
                self.wfile.write(raw)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def stop(self):
        if self.stopped:
            return
        self.stopped = True
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server():
    s = FakeServer()
    yield s
    s.stop()


def snapshot():
    lms = [
        Landmark("door_0", DOOR, (1.0, 0.0, 0.0), visited=True, info={"label": "3010"}),
        Landmark("door_1", DOOR, (5.0, 0.0, 0.0)),
        Landmark("frontier_a", FRONTIER, (9.0, 0.0, 0.0)),
    ]
    return Snapshot(landmarks=lms, robot=Pose2D(0.0, 0.0, 0.0), floor=3)


def backend(server, **kw):
    sleeps = []
    b = OpenAIBackend(
        base_url=server.url, model="gpt-4.1", api_key=KEY, timeout=0.3, backoff=0.5, sleep=sleeps.append, **kw
    )
    return b, sleeps


def test_request_shape_and_answer(server):
    server.script = ["Door 1 is nearest to the East. Chosen landmark: [1]"]
    b, _ = backend(server)
    img = np.zeros((20, 30, 3), np.uint8)
    img[:, :10] = (255, 0, 0)
    choice = b.choose_landmark("Room 3027", snapshot(), img)
    assert choice.index == 1
    req = server.requests[0]
    assert req["model"] == "gpt-4.1"
    assert req["messages"][0] == {"role": "system", "content": system_prompt()}
    user = req["messages"][1]
    assert user["role"] == "user"
    text_part, image_part = user["content"]
    assert text_part["type"] == "text" and "trying to find Room 3027." in text_part["text"]
    assert '"name": "Visited_a door_3010"' in text_part["text"]
    url = image_part["image_url"]["url"]
    assert image_part["type"] == "image_url" and url.startswith("data:image/png;base64,")
    png = base64.b64decode(url.split(",", 1)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert server.headers[0]["Authorization"] == f"Bearer {KEY}"
    rec = choice.record
    assert rec.tokens_in == 100 and rec.tokens_out == 10 and rec.attempts == 1
    assert rec.cost_usd == 0.0  # a loopback server is free (list prices: tests/test_vlm_accounting.py)
    assert rec.prompt[1]["content"][1]["image_url"]["url"].startswith("sha256:")


def test_retries_on_429_500_and_timeout(server):
    server.script = [429, 500, "sleep", "3027; 0.91"]
    b, sleeps = backend(server)
    reading = b.read_label(np.zeros((10, 10, 3), np.uint8))
    assert reading.value == "3027" and reading.confidence == pytest.approx(0.91)
    assert reading.record.attempts == 4
    assert sleeps == [0.5, 1.0, 2.0]  # exponential backoff, injected sleep


def test_gives_up_after_bounded_retries(server):
    server.script = [503] * 10
    b, sleeps = backend(server, max_retries=2)
    with pytest.raises(BackendError, match="failed after 3 attempts"):
        b.choose_interaction("Room 3027", "None")
    assert len(server.requests) == 3 and len(sleeps) == 2


def test_client_error_is_not_retried(server):
    server.script = [401]
    b, _ = backend(server)
    with pytest.raises(BackendError, match="HTTP 401"):
        b.choose_interaction("Room 3027", "None")
    assert len(server.requests) == 1


def test_reask_on_malformed_then_success(server):
    server.script = [
        "I think it's the left one",
        "{'left': ['3001-3012'], 'right': [], 'forward': ['Elevators'], 'backwards': []}",
    ]
    b, _ = backend(server)
    reading = b.read_sign(np.zeros((10, 10, 3), np.uint8))
    assert reading.rows == {"left": ["3001-3012"], "right": [], "forward": ["Elevators"], "backwards": []}
    second = server.requests[1]["messages"]
    assert second[2] == {"role": "assistant", "content": "I think it's the left one"}
    assert second[3]["role"] == "user" and "not in the required format" in second[3]["content"]
    assert reading.record.response[0] == "I think it's the left one" and len(reading.record.response) == 2
    assert reading.record.attempts == 2 and reading.record.error == ""
    assert reading.record.tokens_in == 200


def test_visited_choice_is_reasked(server):
    server.script = ["[0]", "Chosen landmark: [2]"]
    b, _ = backend(server)
    assert b.choose_landmark("Room 3027", snapshot(), None).index == 2
    assert "already visited" in server.requests[1]["messages"][-1]["content"]
    assert len(server.requests[0]["messages"][1]["content"]) == 1  # no map image: text only


def test_persistent_garbage_raises(server):
    server.script = ["banana"] * 5
    b, _ = backend(server, max_reasks=2)
    with pytest.raises(BackendError, match="still malformed after 3 tries"):
        b.write_note("Room 3027", "North", None, "Robot: hi\nPerson: go left")
    assert len(server.requests) == 3


def test_key_redacted_everywhere(server, caplog):
    server.script = [500, "2"]
    b, _ = backend(server)
    with caplog.at_level(logging.DEBUG):
        out = b.choose_interaction("Room 3027", "None")
    assert out.kind == 2
    assert KEY not in repr(b) and KEY not in str(b) and "***" in repr(b)
    assert KEY not in json.dumps(out.record.__dict__, default=str)
    assert KEY not in caplog.text
    assert "retry 1/4" in caplog.text


def test_record_then_replay_offline(server, tmp_path):
    path = tmp_path / "cache.jsonl"
    server.script = ["garbage", "Chosen landmark: [1]", "3027; 0.80"]
    b, _ = backend(server, cache=ResponseCache(path, "record"))
    img = np.full((8, 8, 3), 7, np.uint8)
    c1 = b.choose_landmark("Room 3027", snapshot(), img)
    l1 = b.read_label(img)
    assert KEY not in path.read_text()
    server.stop()
    r, _ = backend(server, cache=ResponseCache(path, "replay"))
    c2 = r.choose_landmark("Room 3027", snapshot(), img)
    l2 = r.read_label(img)
    assert (c2.index, c2.reasoning, l2.value, l2.confidence) == (c1.index, c1.reasoning, l1.value, l1.confidence)
    assert c2.record.cached and c2.record.response == c1.record.response
    with pytest.raises(BackendError, match="not recorded"):
        r.read_label(np.zeros((8, 8, 3), np.uint8))


def test_missing_key_for_openai_is_clear(monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.delenv("REASONNAV_API_KEY", raising=False)
    b = OpenAIBackend()
    with pytest.raises(BackendError, match="no API key"):
        b.choose_interaction("Room 1", "None")


def test_connection_refused_is_retried_then_error():
    sleeps = []
    b = OpenAIBackend(base_url="http://127.0.0.1:9/v1", api_key=KEY, max_retries=1, sleep=sleeps.append)
    with pytest.raises(BackendError, match="connection error"):
        b.choose_interaction("Room 1", "None")
    assert len(sleeps) == 1


def test_parsers():
    assert parse_label("-1; 0.90") == (-1, 0.9)
    assert parse_label("Room B214; 0.7") == ("B214", 0.7)
    with pytest.raises(ValueError):
        parse_label("3027; 1.5")
    assert parse_sign('```json\n{"left": "A", "Backward": ["B"]}\n```') == {
        "left": ["A"],
        "right": [],
        "forward": [],
        "backwards": ["B"],
    }
    with pytest.raises(ValueError, match="unknown key"):
        parse_sign("{'up': []}")
