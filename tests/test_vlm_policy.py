"""The VLM failure policy (reasonnav.vlm.policy): visible fallbacks, refused requests, repeated failures.

Real OpenAIBackend against the loopback FaultServer (reasonnav.vlm.bench); no mocks of the client.
"""

import numpy as np
import pytest

from reasonnav.perception.landmarks import DOOR, FRONTIER, Landmark, Snapshot
from reasonnav.types import Pose2D
from reasonnav.vlm.base import BackendError, CallRecord
from reasonnav.vlm.bench import FaultServer
from reasonnav.vlm.factory import make_backend
from reasonnav.vlm.openai_backend import OpenAIBackend
from reasonnav.vlm.policy import (
    BackendRefused,
    BackendStopped,
    BackendUnavailable,
    GuardedBackend,
    decision_source,
    episode_backend_stats,
    format_stats,
    guard_backends,
)


def snapshot() -> Snapshot:
    lms = [
        Landmark("door_0", DOOR, (1.0, 0.0, 0.0), visited=True, info={"label": "3010"}),
        Landmark("door_1", DOOR, (5.0, 0.0, 0.0)),
        Landmark("frontier_a", FRONTIER, (9.0, 0.0, 0.0)),
    ]
    return Snapshot(landmarks=lms, robot=Pose2D(0.0, 0.0, 0.0), floor=3)


def client(url: str, **kw) -> OpenAIBackend:
    kw.setdefault("max_retries", 1)
    return OpenAIBackend(base_url=url, model="m", api_key="sk-test", timeout=0.5, backoff=0.0, sleep=lambda s: None,
                         **kw)


def guarded(url: str, limit: int = 3, **kw) -> tuple[GuardedBackend, list[str]]:
    warnings: list[str] = []
    g = GuardedBackend(client(url, **kw), decision_fallback=make_backend("closest"),
                       reading_fallback=make_backend("offline"), max_consecutive_failures=limit,
                       on_warning=warnings.append)
    return g, warnings


def test_401_is_refused_once_and_stops_the_episode():
    with FaultServer(always=401) as srv:
        g, warnings = guarded(srv.url)
        with pytest.raises(BackendStopped) as info:
            g.choose_landmark("Room 3027", snapshot(), None)
        assert srv.requests == 1  # never retried
        assert not isinstance(info.value, BackendError)  # leaves catching BackendError do not swallow it
        line = str(info.value)
        assert line.startswith("backend refused: ") and "\n" not in line
        assert "HTTP 401" in line and srv.url in line and "model m" in line and "Incorrect API key" in line
        with pytest.raises(BackendStopped):  # every later call stops too, without a request
            g.read_label(np.zeros((8, 8, 3), np.uint8))
        assert srv.requests == 1 and not warnings
        assert g.stats()["stopped"] == line


def test_404_and_plain_400_are_refused_by_the_client():
    with FaultServer(always=404) as srv:
        with pytest.raises(BackendRefused, match="HTTP 404 .*model does not exist"):
            client(srv.url).choose_interaction("Room 3027", "None")
    with FaultServer(always=400) as srv:
        with pytest.raises(BackendRefused, match="HTTP 400"):
            client(srv.url).choose_interaction("Room 3027", "None")
        assert srv.requests == 1


def test_reading_fallback_is_the_offline_reader_and_warns_once():
    with FaultServer(fault_rate=1.0, seed=3) as srv:  # every request faults: each call fails for good
        g, warnings = guarded(srv.url, limit=10)
        img = np.zeros((40, 60, 3), np.uint8)
        out = g.read_label(img)
        assert out.record.fallback == "offline" and "openai failed" in out.record.error
        out2 = g.read_sign(img)
        assert out2.record.fallback == "offline"
        choice = g.choose_landmark("Room 3027", snapshot(), None)
        assert choice.record.fallback == "closest" and choice.index == 1
        assert decision_source(choice.record) == "fallback:closest"
        assert len(warnings) == 1 and "offline answered instead" in warnings[0]
        st = g.stats()
        assert st["fallbacks"] == 3 and st["calls"] == 3 and st["fallbacks_by_kind"]["read_label"] == 1


def test_consecutive_failures_end_as_backend_unavailable():
    with FaultServer(fault_rate=1.0, seed=1) as srv:
        g, _ = guarded(srv.url, limit=3)
        img = np.zeros((8, 8, 3), np.uint8)
        g.read_label(img)
        g.read_label(img)
        with pytest.raises(BackendUnavailable) as info:
            g.read_label(img)
        assert info.value.reason == "backend unavailable"
        assert "3 consecutive calls" in str(info.value) and srv.url in str(info.value)


def test_a_success_resets_the_count():
    with FaultServer(fault_rate=0.0) as srv:
        g, _ = guarded(srv.url, limit=2)
        g.consecutive_failures = 1
        assert g.choose_interaction("Room 3027", "None").kind == 2
        assert g.consecutive_failures == 0


def _dead_url() -> str:
    import socket

    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    url = f"http://127.0.0.1:{sock.getsockname()[1]}/v1"
    sock.close()
    return url


def test_dead_server_gives_up_fast_after_the_first_failed_call():
    sleeps: list[float] = []
    backend = OpenAIBackend(base_url=_dead_url(), model="m", timeout=0.5, max_retries=4, backoff=1.0,
                            sleep=sleeps.append)
    g = GuardedBackend(backend, decision_fallback=make_backend("closest"), reading_fallback=make_backend("offline"))
    g.choose_landmark("Room 3027", snapshot(), None)
    assert sleeps == [0.25, 0.5, 1.0, 2.0]  # nothing listens: short delays, not the 1-2-4-8 s backoff
    g.choose_interaction("Room 3027", "None")
    assert sleeps[4:] == [0.25]  # later calls retry once, until the server answers again
    with pytest.raises(BackendUnavailable):
        g.choose_interaction("Room 3027", "None")
    assert sum(sleeps) == 4.25


def test_preflight_stops_before_the_first_call():
    sleeps: list[float] = []
    g = GuardedBackend(OpenAIBackend(base_url=_dead_url(), model="m", sleep=sleeps.append))
    stop = g.preflight()
    assert isinstance(stop, BackendUnavailable) and "no server answers at" in str(stop) and "model m" in str(stop)
    assert sleeps == [0.5, 0.5]
    with pytest.raises(BackendStopped):
        g.choose_interaction("Room 3027", "None")
    with FaultServer(always=401) as srv:
        g = GuardedBackend(client(srv.url))
        assert str(g.preflight()).startswith("backend refused: openai: HTTP 401 from ")
        assert srv.gets == 1 and srv.requests == 0  # GET /models, not a chat call: no tokens
    with FaultServer() as srv:
        g = GuardedBackend(client(srv.url))
        assert g.preflight() is None and g.choose_interaction("Room 3027", "None").kind == 2
    with FaultServer() as srv:  # a server without the endpoint (404) passes: the chat calls will tell
        g = GuardedBackend(client(srv.url.replace("/v1", "/other")))
        assert g.preflight() is None


def test_offline_backend_errors_do_not_count_against_the_policy():
    g, closest = guard_backends("offline")
    assert closest is not None and g.remote is False
    empty = Snapshot(landmarks=[Landmark("door_0", DOOR, (1.0, 0.0, 0.0), visited=True)], robot=Pose2D(0, 0, 0))
    for _ in range(5):
        with pytest.raises(BackendError):
            g.choose_landmark("Room 3027", empty, None)
    assert g.stopped is None
    assert g.stats()["cost_usd"] == 0.0 and g.stats()["price"] == "local"


def test_decision_sources_and_summary_line():
    assert decision_source(CallRecord("choose_landmark", "openai")) == "vlm"
    assert decision_source(CallRecord("choose_landmark", "offline")) == "offline"
    assert decision_source(CallRecord("choose_landmark", "closest")) == "closest"
    assert decision_source(CallRecord("choose_landmark", "closest", fallback="closest")) == "fallback:closest"
    assert decision_source(None) == "fallback:closest"
    g, _ = guard_backends("offline")
    stats = episode_backend_stats(g, [{"kind": "decision", "source": "offline"}, {"kind": "decision",
                                                                                  "source": "fallback:closest"}])
    assert stats["decision_sources"] == {"fallback:closest": 1, "offline": 1}
    line = format_stats({**stats, "cost_usd": None}, stats["decision_sources"])
    assert "cost unknown" in line and "fallback:closest 1" in line and "0 fallbacks" in line
