"""Token accounting, prices and model compatibility of the OpenAI-compatible backend (loopback server)."""

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from reasonnav.vlm.base import BackendError
from reasonnav.vlm.openai_backend import OpenAIBackend, load_vlm_config
from reasonnav.vlm.policy import BackendRefused


class ScriptServer:
    """Answers from a script of (status, body dict); counts the usage it reports, like a real server's bill."""

    def __init__(self, script):
        self.script = list(script)
        self.bodies: list[dict] = []
        self.tokens_in = self.tokens_out = 0
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                outer.bodies.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
                status, body = outer.script.pop(0) if outer.script else (200, _ok("no script"))
                usage = body.get("usage") or {}
                outer.tokens_in += usage.get("prompt_tokens", 0)
                outer.tokens_out += usage.get("completion_tokens", 0)
                raw = json.dumps(body).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(raw)))
                self.end_headers()
                self.wfile.write(raw)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def _ok(text, t_in=100, t_out=10):
    return {"choices": [{"message": {"content": text}}], "usage": {"prompt_tokens": t_in, "completion_tokens": t_out}}


@pytest.fixture
def make_server():
    servers = []

    def make(script):
        servers.append(ScriptServer(script))
        return servers[-1]

    yield make
    for s in servers:
        s.close()


def client(url, **kw):
    return OpenAIBackend(base_url=url, model="gpt-4.1", api_key="sk-x", timeout=1.0, backoff=0.0, sleep=lambda s: None,
                         **kw)


def test_every_response_is_counted_retries_reasks_and_failures(make_server):
    srv = make_server([
        (500, {"error": {"message": "overloaded"}, "usage": {"prompt_tokens": 7, "completion_tokens": 0}}),
        (200, _ok("no idea", 120, 5)),  # malformed: re-asked
        (200, _ok("2", 130, 1)),
        (200, _ok("banana", 90, 3)),  # a call that fails for good after its re-asks
        (200, _ok("still banana", 95, 4)),
        (200, _ok("banana again", 99, 2)),
    ])
    b = client(srv.url, max_reasks=2)
    assert b.choose_interaction("Room 3027", "None").kind == 2
    with pytest.raises(BackendError) as info:
        b.choose_interaction("Room 3027", "None")
    failed = info.value.record
    assert (failed.tokens_in, failed.tokens_out) == (90 + 95 + 99, 3 + 4 + 2)  # a failed call keeps its tokens
    t = b.usage_totals()
    assert (t["tokens_in"], t["tokens_out"]) == (srv.tokens_in, srv.tokens_out) == (541, 15)
    assert t["requests"] == 6 and t["retries"] == 1 and t["reasks"] == 3 and t["failed_calls"] == 1


def test_prices_loopback_free_configured_list_and_unknown(make_server):
    srv = make_server([(200, _ok("2", 1_000_000, 100_000))] * 4)
    free = client(srv.url)
    free.choose_interaction("Room 3027", "None")
    assert free.usage_totals()["cost_usd"] == 0.0 and free.usage_totals()["price"] == "free"
    listed = client(srv.url, free=False)
    listed.choose_interaction("Room 3027", "None")
    assert listed.usage_totals()["cost_usd"] == pytest.approx(2.0 + 0.8) and listed.usage_totals()["price"] == "list"
    configured = client(srv.url, prices={"gpt-4.1": [1.0, 2.0]})
    configured.choose_interaction("Room 3027", "None")
    assert configured.usage_totals()["cost_usd"] == pytest.approx(1.2)
    assert configured.usage_totals()["price"] == "configured"
    unknown = OpenAIBackend(base_url=srv.url, model="my-local-llava", api_key="k", free=False, sleep=lambda s: None)
    unknown.choose_interaction("Room 3027", "None")
    assert unknown.usage_totals()["cost_usd"] is None and unknown.usage_totals()["price"] == "unknown"


def test_token_parameter_and_temperature_by_server_and_model():
    wire = [{"role": "user", "content": "hi"}]
    openai = OpenAIBackend(base_url="https://api.openai.com/v1", model="gpt-4.1", api_key="k")
    assert openai.request_body(wire) == {"model": "gpt-4.1", "messages": wire, "max_completion_tokens": 1024,
                                         "temperature": 0.0}
    reasoning = OpenAIBackend(base_url="http://localhost:8000/v1", model="o3-mini")
    assert "temperature" not in reasoning.request_body(wire)
    assert reasoning.request_body(wire)["max_completion_tokens"] == 1024
    local = OpenAIBackend(base_url="http://localhost:8000/v1", model="qwen2.5-vl", temperature=0.3, max_tokens=50)
    assert local.request_body(wire) == {"model": "qwen2.5-vl", "messages": wire, "max_tokens": 50, "temperature": 0.3}
    assert "temperature" not in OpenAIBackend(base_url="http://localhost:1/v1", temperature=None).request_body(wire)


def test_400_unsupported_parameter_is_retried_once_without_it(make_server):
    srv = make_server([
        (400, {"error": {"message": "Unsupported parameter: 'max_tokens' is not supported with this model. Use "
                         "'max_completion_tokens' instead.", "param": "max_tokens", "code": "unsupported_parameter"}}),
        (400, {"error": {"message": "Unsupported value: 'temperature' does not support 0 with this model.",
                         "param": "temperature", "code": "unsupported_value"}}),
        (200, _ok("2")),
        (200, _ok("3")),
    ])
    b = client(srv.url)
    assert b.choose_interaction("Room 3027", "None").kind == 2
    first, second, third = srv.bodies[:3]
    assert "max_tokens" in first and "temperature" in first
    assert "max_completion_tokens" in second and "max_tokens" not in second and "temperature" in second
    assert "temperature" not in third and third["max_completion_tokens"] == 1024
    assert b.choose_interaction("Room 3027", "None").kind == 3  # the fix sticks
    assert "temperature" not in srv.bodies[3] and "max_tokens" not in srv.bodies[3]
    assert b.usage_totals()["compat"] == ["max_tokens renamed max_completion_tokens", "temperature dropped"]


def test_400_not_about_a_parameter_or_twice_the_same_is_refused(make_server):
    bad = {"error": {"message": "Unsupported parameter: 'temperature'", "param": "temperature"}}
    srv = make_server([(400, bad), (400, bad)])
    b = client(srv.url)
    with pytest.raises(BackendRefused, match="HTTP 400 .*temperature"):
        b.choose_interaction("Room 3027", "None")
    assert len(srv.bodies) == 2
    srv2 = make_server([(400, {"error": {"message": "image too large"}})])
    with pytest.raises(BackendRefused, match="image too large"):
        client(srv2.url).choose_interaction("Room 3027", "None")


def test_run_flags_and_config_file_reach_the_client(tmp_path: Path, monkeypatch):
    from reasonnav.cli import CliError, _openai_config, build_parser
    from reasonnav.episode import make_backends

    monkeypatch.delenv("REASONNAV_BASE_URL", raising=False)
    cfg_file = tmp_path / "vlm.yaml"
    cfg_file.write_text("model: llava\ntimeout: 12\nretries: 1\ntemperature: 0.2\nmax_tokens: 300\n"
                        "prices: {llava: [0.5, 1.5]}\nmax_consecutive_failures: 5\n")
    args = build_parser().parse_args(["run", "--backend", "openai", "--base-url", "http://127.0.0.1:9/v1",
                                      "--vlm-config", str(cfg_file), "--vlm-timeout", "7.5", "--temperature", "0.7"])
    guard, _ = make_backends("openai", _openai_config(args))
    c = guard.primary
    assert (c.model, c.timeout, c.max_retries, c.temperature, c.max_tokens) == ("llava", 7.5, 1, 0.7, 300)
    assert c.price() == (0.5, 1.5) and guard.max_consecutive_failures == 5
    args = build_parser().parse_args(["run", "--backend", "openai", "--base-url", "http://127.0.0.1:9/v1",
                                      "--vlm-retries", "0", "--temperature", "default"])
    guard, _ = make_backends("openai", _openai_config(args))
    assert guard.primary.max_retries == 0 and guard.primary.temperature is None
    (tmp_path / "bad.yaml").write_text("api_key: sk-nope\n")
    with pytest.raises(ValueError, match="not files"):
        load_vlm_config(tmp_path / "bad.yaml")
    (tmp_path / "typo.yaml").write_text("timout: 3\n")
    args = build_parser().parse_args(["run", "--backend", "openai", "--base-url", "http://127.0.0.1:9/v1",
                                      "--vlm-config", str(tmp_path / "typo.yaml")])
    with pytest.raises(CliError, match="unknown key 'timout'"):
        _openai_config(args)
