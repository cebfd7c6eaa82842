"""A refusing or dead VLM server ends a real episode at once: one line, exit code 3, recorded as such."""

import json
import socket
from pathlib import Path

from reasonnav.cli import main
from reasonnav.vlm.bench import FaultServer
from reasonnav.vlm.policy import EXIT_BACKEND


def _run(tmp_path: Path, url: str, capsys, *extra: str) -> tuple[int, str, str]:
    rc = main(["run", "--world", "small", "--goal", "104", "--backend", "openai", "--base-url", url, "--model", "m1",
               "--out", str(tmp_path / "ep"), "--quiet", *extra])
    out, err = capsys.readouterr()
    return rc, out, err


def test_401_stops_the_episode_with_one_line_and_exit_3(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-401")
    with FaultServer(always=401) as srv:
        rc, out, err = _run(tmp_path, srv.url, capsys)
        assert srv.gets == 1 and srv.requests == 0  # the preflight's GET /models: no chat call, no tokens
    assert rc == EXIT_BACKEND == 3
    errors = [line for line in err.splitlines() if line.startswith("reasonnav: error:")]
    assert len(errors) == 1
    line = errors[0]
    assert "backend refused" in line and "HTTP 401" in line and srv.url in line and "model m1" in line
    assert "Incorrect API key" in line and "sk-test-401" not in err + out
    assert "FAILURE (backend refused" in out and "timeout" not in out
    end = [json.loads(s) for s in (tmp_path / "ep" / "episode.jsonl").read_text().splitlines()][-1]
    assert end["kind"] == "episode_end" and end["failure_reason"].startswith("backend refused")
    assert end["duration"] < 60.0  # robot seconds: the episode did not run to its 900 s limit


def test_dead_server_ends_the_episode_before_it_starts(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    url = f"http://127.0.0.1:{sock.getsockname()[1]}/v1"
    sock.close()
    rc, out, err = _run(tmp_path, url, capsys)
    assert rc == 3
    line = [x for x in err.splitlines() if x.startswith("reasonnav: error:")][0]
    assert "backend unavailable" in line and "no server answers at" in line and url in line and "model m1" in line
    end = [json.loads(s) for s in (tmp_path / "ep" / "episode.jsonl").read_text().splitlines()][-1]
    assert end["failure_reason"].startswith("backend unavailable") and end["decisions"] == 0


def test_failing_server_warns_at_the_first_fallback_then_ends_as_unavailable(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    cfg = tmp_path / "vlm.yaml"
    cfg.write_text("backoff: 0.01\ntimeout: 0.3\n")
    with FaultServer(fault_rate=1.0, seed=4, stall_s=0.6) as srv:  # every chat request faults
        rc, out, err = _run(tmp_path, srv.url, capsys, "--vlm-config", str(cfg))
    assert rc == 3
    assert err.count("reasonnav: warning:") == 1  # announced once, as it happens
    line = [x for x in err.splitlines() if x.startswith("reasonnav: error:")][0]
    assert "backend unavailable: 3 consecutive calls" in line and srv.url in line
    assert "2 fallbacks" in out  # two calls answered by the fallbacks, the third ended the episode
    records = [json.loads(s) for s in (tmp_path / "ep" / "episode.jsonl").read_text().splitlines()]
    assert any(r["kind"] == "warning" for r in records)
    assert records[-1]["failure_reason"].startswith("backend unavailable")
    stats = records[-1]["backend_stats"]
    assert stats["failed_calls"] == 3 and stats["fallbacks"] == 2
    assert (stats["tokens_in"], stats["tokens_out"]) == (srv.tokens_in, srv.tokens_out)
